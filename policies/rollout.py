"""Run closed-loop episodes of a policy in gymnasium environments of the benchmark.

Environment contract: ``obs, info = env.reset(seed=seed)``; ``obs, reward, terminated, truncated,
info = env.step(action)``; ``obs`` a dict with the simulator's observation keys; ``info["status"]``
is ``"running"``, ``"success"`` or a failure reason; ``info["fingertip_force"]`` the sensed
fingertip forces, (5,) normal forces or (5, 3) vectors (reduced to their norm). Force control on or
off is chosen when the caller creates ``env``; the result only records ``variant.force_control``.

:func:`run_policy_episode` runs one trial; :func:`run_policy_episodes` runs several trials in
lockstep, one environment each, and asks the policy for all their chunks in one batched call when
it has ``predict_batch`` (a DiffusionPolicy at batch 5 costs ~2x batch 1 on a CPU core, not 5x).
Each trial keeps its own sampling noise (seeded by its own seed), so a trial's outcome does not
depend on which other trials share its batch beyond floating-point rounding.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Sequence

import numpy as np

from .base import Policy
from .ensembling import TemporalEnsembler
from .variants import Variant, get_variant


def _force_slice(env, n_force_dims: int) -> slice:
    """Where an action holds the fingertip force targets: the hand's layout for a benchmark env
    (:meth:`benchmark.sim.robots.HandSpec.force_slice`), else the last ``n_force_dims`` dims."""
    try:
        return env.unwrapped.world.hand.force_slice
    except AttributeError:
        return slice(-n_force_dims, None)


def _sensed(force) -> np.ndarray:
    f = np.asarray(force, dtype=np.float32)
    return np.linalg.norm(f, axis=-1) if f.ndim == 2 else f.reshape(-1)


class _Trial:
    """One episode's state: observation history, ensembler or open chunk, and the records."""

    def __init__(self, env, seed: int, obs_horizon: int, ensembler: TemporalEnsembler | None,
                 n_action_steps: int, n_force_dims: int, record: Sequence[str] = ()):
        self.env, self.seed, self.ensembler = env, int(seed), ensembler
        self.n_action_steps, self.n_force_dims = n_action_steps, n_force_dims
        self.force_slice = _force_slice(env, n_force_dims)
        if ensembler is not None:
            ensembler.reset()
        obs, _info = env.reset(seed=self.seed)
        self.history = deque([obs] * obs_horizon, maxlen=obs_horizon)  # padded with the first frame
        self.recorded = {k: [np.asarray(obs[k]).copy()] for k in record if k in obs}
        self.actions: list[np.ndarray] = []
        self.sensed: list[np.ndarray] = []
        self.status, self.chunk, self.terminated, self.truncated, self.done = "running", None, False, False, False
        self.t0 = time.perf_counter()
        self.duration_s = 0.0

    def needs_chunk(self, t: int) -> bool:
        return self.ensembler is not None or t % self.n_action_steps == 0

    def step(self, t: int, chunk: np.ndarray | None) -> None:
        if self.ensembler is not None:
            action = self.ensembler.step(chunk)
        else:
            if chunk is not None:
                self.chunk = chunk
            action = np.asarray(self.chunk[t % self.n_action_steps], dtype=np.float32)
        obs, _reward, self.terminated, self.truncated, info = self.env.step(action)
        self.history.append(obs)
        for k, frames in self.recorded.items():
            frames.append(np.asarray(obs[k]).copy())
        self.actions.append(np.asarray(action, dtype=np.float32))
        zero = np.zeros(self.n_force_dims)
        self.sensed.append(_sensed(info.get("fingertip_force", obs.get("fingertip_force", zero))))
        self.status = info.get("status", "running")
        self.done = self.status != "running" or self.terminated or self.truncated
        self.duration_s = time.perf_counter() - self.t0

    def result(self, variant: Variant) -> dict:
        success = self.status == "success"
        if success:
            reason = None
        elif self.status != "running":
            reason = str(self.status)
        else:  # the env ended the episode without a verdict, or the step budget ran out
            reason = "terminated" if self.terminated else "truncated" if self.truncated else "timeout"
        k = self.n_force_dims
        acts = np.stack(self.actions) if self.actions else np.zeros((0, 0), np.float32)
        return {
            "success": bool(success),
            "failure_reason": reason,
            "steps": int(len(self.actions)),
            "duration_s": self.duration_s,
            "predicted_force": acts[:, self.force_slice] if len(self.actions) else np.zeros((0, k), np.float32),
            "sensed_force": np.stack(self.sensed) if self.sensed else np.zeros((0, k), np.float32),
            "actions": acts,
            "seed": self.seed,
            "variant": variant.name,
            "force_control": bool(variant.force_control),
            "recorded": {k: np.stack(v) for k, v in self.recorded.items()},
        }


def _horizons(policy, obs_horizon, n_action_steps) -> tuple[int, int]:
    cfg = getattr(policy, "config", None)
    if obs_horizon is None:  # the policy's own history length, else Diffusion Policy's 2
        obs_horizon = getattr(cfg, "obs_horizon", 2)
    if n_action_steps is None:
        n_action_steps = getattr(cfg, "n_action_steps", 1)
    return int(obs_horizon), int(n_action_steps)


def run_policy_episode(
    env,
    policy: Policy,
    variant: str | Variant,
    seed: int,
    max_steps: int,
    ensembler: TemporalEnsembler | None = None,
    obs_horizon: int | None = None,
    n_action_steps: int | None = None,
    n_force_dims: int = 5,
    record: Sequence[str] = (),
) -> dict:
    """Roll ``policy`` out for at most ``max_steps`` steps.

    With an ``ensembler`` a chunk is predicted every step and the ensembled action executed;
    without, a chunk is predicted every ``n_action_steps`` steps (default: the policy config's
    ``n_action_steps``, else 1) and its rows executed in turn.
    The last ``n_force_dims`` action dims are the predicted fingertip normal forces.
    Returns ``success`` (bool), ``failure_reason`` (None on success; else the env's status, or
    ``"terminated"``/``"truncated"``/``"timeout"`` when it gave none), ``steps``, ``duration_s``,
    ``predicted_force`` (T, 5), ``sensed_force`` (T, 5), ``actions`` (T, A), ``seed``, ``variant``,
    ``force_control``, and ``recorded``: for each observation key in ``record`` (e.g. ``front_rgb``,
    ``tactile``) its frames from the reset on, (T + 1, ...).
    """
    variant = get_variant(variant)
    obs_horizon, n_action_steps = _horizons(policy, obs_horizon, n_action_steps)
    if hasattr(policy, "reset"):
        policy.reset(seed=seed)
    trial = _Trial(env, seed, obs_horizon, ensembler, n_action_steps, n_force_dims, record)
    for t in range(max_steps):
        trial.step(t, policy.predict(list(trial.history)) if trial.needs_chunk(t) else None)
        if trial.done:
            break
    return trial.result(variant)


def run_policy_episodes(
    envs: Sequence,
    policy: Policy,
    variant: str | Variant,
    seeds: Sequence[int],
    max_steps: int,
    make_ensembler: Callable[[], TemporalEnsembler] | None = None,
    obs_horizon: int | None = None,
    n_action_steps: int | None = None,
    n_force_dims: int = 5,
    record: Sequence[str] = (),
) -> list[dict]:
    """``len(seeds)`` trials, trial i in ``envs[i]``, stepped in lockstep; results as
    :func:`run_policy_episode`'s, in seed order. The policy needs ``reset_batch(seeds)`` and
    ``predict_batch(histories, rows)`` (rows: which trials the histories belong to, returning
    (len(rows), H, A)); without them the trials run one after the other in ``envs[0]``."""
    variant = get_variant(variant)
    if not (hasattr(policy, "predict_batch") and hasattr(policy, "reset_batch")):
        return [run_policy_episode(envs[0], policy, variant, s, max_steps, make_ensembler and make_ensembler(),
                                   obs_horizon, n_action_steps, n_force_dims, record) for s in seeds]
    if len(envs) < len(seeds):
        raise ValueError(f"{len(seeds)} trials need as many environments, got {len(envs)}")
    obs_horizon, n_action_steps = _horizons(policy, obs_horizon, n_action_steps)
    policy.reset_batch([int(s) for s in seeds])
    trials = [_Trial(env, s, obs_horizon, make_ensembler and make_ensembler(), n_action_steps, n_force_dims,
                     record) for env, s in zip(envs, seeds)]
    for t in range(max_steps):
        live = [i for i, tr in enumerate(trials) if not tr.done]
        if not live:
            break
        rows = [i for i in live if trials[i].needs_chunk(t)]
        chunks = dict(zip(rows, policy.predict_batch([list(trials[i].history) for i in rows], rows))) if rows else {}
        for i in live:
            trials[i].step(t, chunks.get(i))
    return [tr.result(variant) for tr in trials]
