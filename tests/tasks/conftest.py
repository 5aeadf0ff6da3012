"""Shared hooks of the task tests."""

from dataclasses import dataclass

import pytest

from collectors.oracle import run_oracle


@dataclass
class LetGo:
    seed: int
    status_at_release: str      # the task's status on the step before the hand opened ("running": held, intact)
    status: str                 # the episode's final status
    squeeze_after: float        # largest value of ``probe`` from the release on (0 without a probe)


def _let_go(env, seed: int, phase: str, after_s: float, probe=None) -> LetGo:
    """Run the oracle on ``seed`` and, ``after_s`` into ``phase``, open the hand and drop the force
    targets. Records the status just before the hand opened, so that a test asserts the release's
    consequence only where the object was still held and intact when it let go."""
    state = {"last": "running", "at_release": None, "probe": 0.0}

    def override(name, t, a):
        if name == phase and t > after_s:
            if state["at_release"] is None:
                state["at_release"] = state["last"]
            a[6:6 + env.hand.n_act] = env.hand.open_ctrl
            a[-5:] = 0.0
        return a

    def recorder(obs, action, info):
        state["last"] = info["status"]
        if state["at_release"] is not None and probe is not None:
            state["probe"] = max(state["probe"], float(probe(env)))

    r = run_oracle(env, seed, override=override, recorder=recorder)
    return LetGo(seed, state["at_release"] or r.status, r.status, state["probe"])


@pytest.fixture
def let_go():
    """``let_go(env, seed, phase, after_s, probe=None) -> LetGo``: the oracle opens the hand mid-phase."""
    return _let_go
