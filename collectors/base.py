"""The collector contract, the collection env, and the privileged ``oracle`` collector.

A collector turns one (task, seed) into one recorded attempt, successful or not::

    collector = make_collector("kinesthetic", {"operator.video_delay_ms": "0"})
    env = make_collection_env(collector, "bottle_picking", "inspire", height=96, width=128)
    episode = collector.collect(env, "bottle_picking", seed=0)      # -> benchmark.dataset.Episode

``Episode.data`` (T frames at the policy rate, 10 Hz; frame 0 is the state after reset, frame T-1
the state the attempt ended in), see :mod:`collectors.recording`:

    front_rgb, wrist_rgb        (T, H, W, 3) uint8   (kinesthetic: with the operator visible)
    tactile                     (T, 5, 120, 3) float32 N, pad frames (normal, shear-x, shear-y)
    fingertip_force             (T, 5, 3) float32 N
    ee_pose                     (T, 6) float32  tcp position (m), rotation vector (rad)
    hand_qpos                   (T, 12) float32 rad
    object_state                (T, S) float32  the true scene (privileged; SceneState.vector)
    action                      (T, 6 + n_act + 5) float32 (collector-specific meaning, see each)
    qpos, qvel                  (T, nq), (T, nv) float64  simulator state
    mocap_pos, mocap_quat       (T, nmocap, 3), (T, nmocap, 4) float64 (operator bodies; nmocap may be 0)
    time                        (T,) float64 s
    phase                       (T,) int16 skill phase index (-1: none)
    operator_mask_front/_wrist  (T, H, W) bool  pixels of the operator's bodies (all False without)

``Episode.meta``: task, collector, hand, seed, success, failure_reason, duration_s (simulated
demonstration time = human time), cpu_s (compute cost, set by :meth:`Collector.record`), operator
(parameters), model_fingerprint, collector_info
(collector-specific; with a simulated human operator also phase_log, counts, ``time_by_activity``
and ``phase_time``: where the time went, :mod:`collectors.operator.timing`), extra (image size,
task and collector parameters, recorded model changes: what
:func:`collectors.replay.episode_renderer` needs to rebuild the scene).
"""

from __future__ import annotations

import time
from typing import ClassVar

import numpy as np

from benchmark.dataset import Episode
from benchmark.sim.scene import SceneConfig

from .operator.params import OperatorParams


class Collector:
    """Base class. Subclasses set ``name`` and implement :meth:`collect`.

    ``operator``: the simulated human's parameters (ignored by collectors without one).
    ``max_demo_s``: cap on the simulated attempt (s); an attempt cut there fails with
    ``failure_reason="capped"`` (tests, smoke runs). Other keyword parameters are refused unless a
    subclass declares them in ``PARAMS`` (name -> default).
    """

    name: ClassVar[str] = "?"
    PARAMS: ClassVar[dict] = {}

    def __init__(self, operator: OperatorParams | None = None, max_demo_s: float | None = None, **params):
        if isinstance(operator, dict):
            operator = OperatorParams.from_overrides(operator)
        self.operator = operator or OperatorParams()
        self.max_demo_s = None if max_demo_s is None else float(max_demo_s)
        unknown = set(params) - set(self.PARAMS)
        if unknown:
            raise ValueError(f"unknown {self.name} collector parameter(s) {sorted(unknown)}; "
                             f"valid: {sorted(self.PARAMS) + ['max_demo_s', 'operator']}")
        self.params = {**self.PARAMS, **params}

    def scene_hooks(self, hand: str) -> list:
        """MjSpec hooks ``hook(spec, hand_spec)`` adding the collector's bodies (e.g. the operator)."""
        return []

    def env_kwargs(self) -> dict:
        """Extra keyword arguments for ``benchmark.make`` (e.g. force control off while recording)."""
        return {}

    def collector_params(self) -> dict:
        """What rebuilds an identical collector (stored in the episode metadata)."""
        return {**self.params, "max_demo_s": self.max_demo_s}

    def collect(self, env, task_name: str, seed: int) -> Episode:
        """One attempt on ``env`` (built by :func:`make_collection_env`), recorded whether it
        succeeds or not."""
        raise NotImplementedError

    def record(self, env, task_name: str, seed: int) -> Episode:
        """:meth:`collect`, with the attempt's compute cost in ``meta["cpu_s"]``: the process's CPU
        seconds (all threads: simulation, rendering, the operator model) from reset to the recorded
        episode. What the collection table divides by the successes (CPU seconds per successful
        demonstration, the throughput the policy study's ~1000 demonstrations need)."""
        c0 = time.process_time()
        ep = self.collect(env, task_name, seed)
        ep.meta["cpu_s"] = round(time.process_time() - c0, 3)
        return ep

    def _check_env(self, env, task_name: str) -> None:
        if env.task.name != task_name:
            raise ValueError(f"env was built for task {env.task.name!r}, asked to collect {task_name!r}")
        if getattr(env, "kinedex_collector", self.name) != self.name:
            raise ValueError(f"env was built for collector {env.kinedex_collector!r}; build it with "
                             f"make_collection_env for {self.name!r}")

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"


def make_collection_env(collector: Collector, task: str, hand: str = "inspire", height: int = 96, width: int = 128,
                        task_params: dict | None = None):
    """The env a collector records on: rendering at ``height`` x ``width``, the collector's scene
    hooks (operator bodies) and env options."""
    import benchmark.env as E

    kw = dict(collector.env_kwargs())
    env = E.make(task, hand=hand, render=True, height=int(height), width=int(width), task_params=task_params,
                 scene=SceneConfig(hooks=list(collector.scene_hooks(hand))), **kw)
    env.kinedex_collector = collector.name
    env.kinedex_task_params = dict(task_params or {})
    return env


class OracleCollector(Collector):
    """Privileged demonstrations: :func:`collectors.oracle.run_oracle` (true state, position-
    controlled hand with force targets), recorded. Action = the commanded action.

    ``action_noise_m``: std (m) of Gaussian noise added to the tcp position the robot is *sent*
    each step, while the *recorded* action stays the oracle's clean command (DART, Laskey et al.
    2017, "DART: Noise Injection for Robust Imitation Learning"): the oracle plans every step from
    the true state, so the demos show how to come back from the small errors a learned policy
    makes, the states behaviour cloning otherwise never sees (0: noiseless demos).

    ``action_noise_contact_m``: the noise's std (m) after the hand's first contact (a frame whose summed
    fingertip normal force exceeds ``CONTACT_N``); 0 by default, so that the noise is the reach error
    a learned policy makes and must recover from. In contact a position error of the stiff
    position-controlled hand is a force change, and what an object survives differs: the bottle
    takes 5 mm per step (93 of 100 demos succeed, seeds 0-99), the egg 1 mm (4/4; 3 mm: 1/6), the
    paper cup not even 1 mm (1/6: crushed at 3 N). Gated frame by frame instead of from the first
    touch on, the noise came back whenever a closing finger lost touch for a step and crushed the
    cup in the next (seed 0, close_3: 3.0 N)."""

    name = "oracle"
    PARAMS: ClassVar[dict] = {"action_noise_m": 0.0, "action_noise_contact_m": 0.0}
    #: N: summed fingertip normal force above which the hand has touched something (DART noise gating)
    CONTACT_N = 0.05

    def collect(self, env, task_name: str, seed: int) -> Episode:
        from .oracle import run_oracle
        from .recording import Recorder, build_meta

        self._check_env(env, task_name)
        w = env.world
        rec = Recorder(env)
        render = w.cfg.render
        w.cfg.render = False          # env.step must not render: the recorder renders once per frame
        cmds = []
        cap = self.max_demo_s
        sigma = float(self.params["action_noise_m"])
        sigma_contact = float(self.params["action_noise_contact_m"])
        noise_rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x44415254]))
        clean: list[np.ndarray] = []
        touched = [False]

        def perturb(_phase, _t, action):
            clean.append(np.asarray(action, dtype=np.float32).copy())
            std = sigma_contact if touched[0] else sigma
            if std <= 0:
                return action
            noisy = np.array(action, dtype=float)
            noisy[:3] += noise_rng.normal(0.0, std, 3)
            return noisy

        class _Capped(Exception):
            pass

        def after_step(obs, action, info):
            cmds.append(clean[-1])     # what the oracle commanded, not the perturbed action sent
            touched[0] = touched[0] or float(np.sum(info["fingertip_force"])) > self.CONTACT_N
            rec.frame(-1)
            if cap is not None and w.time >= cap - 1e-9 and info["status"] == "running":
                raise _Capped

        try:
            capped = False
            try:
                res = run_oracle(env, seed, recorder=after_step, on_reset=lambda obs: rec.frame(-1),
                                 override=perturb)
                status = res.status
            except _Capped:
                capped, status = True, "capped"
        finally:
            w.cfg.render = render
        # frame 0 is the reset state and frame t + 1 the state command t led to: the action taken
        # after seeing frame t is command t (the final frame repeats the last command)
        actions = np.stack(cmds + cmds[-1:])
        data = rec.arrays(actions)
        success = status == "success"
        info = {"steps": len(cmds), "capped": capped}
        return Episode(data, build_meta(env, self, task_name, seed, success, None if success else status,
                                        float(w.time), info, rec))


__all__ = ["Collector", "OracleCollector", "make_collection_env"]
