"""Performance probes for ``make perf``: figures and ratios measured in the same run.

Each probe returns a dict of named figures; targets are printed beside them, never asserted in
tests. The machines are noisy: every timing is a median over repeats.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import mujoco
import numpy as np

PROBES: dict[str, Callable[[], dict]] = {}


def probe(name: str):
    def add(fn):
        PROBES[name] = fn
        return fn
    return add


def _median_time(fn, repeats: int = 5, number: int = 1) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        ts.append((time.perf_counter() - t) / number)
    return float(np.median(ts))


def _oracle_actions(task: str, hand: str = "xhand", seed: int = 0):
    import benchmark.env as E
    from collectors.oracle import run_oracle

    env = E.make(task, hand=hand, render=False)
    res = run_oracle(env, seed)
    return env, res


@probe("env_step")
def env_step_vs_mj_step(tasks: tuple[str, ...] | None = None) -> dict:
    """Env step without rendering vs the bare mj_step calls it makes: each env step is followed
    at once by the same 50 physics steps from the same state and controls on a second MjData, so
    both see the same machine load."""
    from benchmark.tasks import TASKS

    spec = mujoco.mjtState.mjSTATE_INTEGRATION   # incl. warm start, so the solver does the same work
    out = {}
    for task in tasks or TASKS.names():
        env, res = _oracle_actions(task)
        w = env.world
        env.reset(seed=0)
        m = w.model
        d2 = mujoco.MjData(m)
        state = np.empty(mujoco.mj_stateSize(m, spec))
        t_env, t_bare = [], []
        for a in res.actions:
            mujoco.mj_getState(m, w.data, state, spec)
            t = time.perf_counter()
            w.step(a)
            t_env.append(time.perf_counter() - t)
            mujoco.mj_setState(m, d2, state, spec)
            d2.ctrl[:] = w.data.ctrl
            t = time.perf_counter()
            mujoco.mj_step(m, d2, nstep=w.n_substeps)
            t_bare.append(time.perf_counter() - t)
        env_ms, bare_ms = 1e3 * np.median(t_env), 1e3 * np.median(t_bare)
        out[task] = {"env_step_ms": env_ms, "mj_step_ms": bare_ms, "ratio": env_ms / bare_ms,
                     "target_ratio": 1.5}
    return out


@probe("render")
def render_cameras(sizes: tuple[tuple[int, int], ...] = ((96, 128), (48, 64))) -> dict:
    """Both cameras' render time per frame at each size, against the policy step's physics and
    against the same cameras drawing round primitives with MuJoCo's default tessellation (the
    peer of :func:`benchmark.sim.cameras.tessellation`), measured in the same run."""
    return {f"{h}x{w}": _render_at(h, w) for h, w in sizes}


def _render_at(height: int, width: int) -> dict:
    from benchmark.sim.cameras import DEFAULT_SLICES, DEFAULT_STACKS, Cameras
    from benchmark.sim.world import World, WorldConfig
    from benchmark.tasks import make_task

    w = World(make_task("bottle_picking"), WorldConfig(height=height, width=width))
    w.reset(0)
    w.observe()
    cams, d = w.cameras, w.data
    both = _median_time(lambda: cams.rgb(d), repeats=7, number=10)
    seg = _median_time(lambda: cams.segmentation(d), repeats=5, number=5)
    bare = _median_time(lambda: mujoco.mj_step(w.model, d, nstep=50), repeats=7, number=10)
    slices = [int(w.model.vis.quality.numslices), int(w.model.vis.quality.numstacks)]
    peer = Cameras(w.model, height, width, slices=(DEFAULT_SLICES, DEFAULT_STACKS))
    peer.rgb(d)
    default = _median_time(lambda: peer.rgb(d), repeats=7, number=10)
    ours, theirs = cams.rgb(d), peer.rgb(d)
    diff = float(np.mean([np.abs(ours[c].astype(int) - theirs[c].astype(int)).mean() for c in cams.cameras]))
    peer.close()
    return {"both_cameras_ms": 1e3 * both, "target_ms": 10.0, "segmentation_both_ms": 1e3 * seg,
            "render_vs_policy_step_physics": both / bare, "slices_stacks": slices,
            "default_tessellation_ms": 1e3 * default, "speedup_vs_default_tessellation": default / both,
            "mean_abs_pixel_change_vs_default": diff}


@probe("tactile")
def tactile_spreading() -> dict:
    import benchmark.env as E
    from collectors.oracle import run_oracle

    env = E.make("free_object", render=False)
    res = run_oracle(env, 0)
    # hold the final grasp state: contacts on three pads
    w = env.world
    env.reset(seed=0)
    for a in res.actions[: int(np.argmax(res.fingertip_force.sum(1) > 1.0)) + 5]:
        w.step(a)
    n_contacts = int((w.tactile.contacts(w.data)[2]).sum())
    t = _median_time(lambda: w.tactile.read(w.data), repeats=7, number=200)
    return {"spread_ms_per_obs": 1e3 * t, "target_ms": 0.3, "active_contacts": n_contacts}


@probe("oracle_rtf")
def oracle_real_time_factor() -> dict:
    import benchmark.env as E
    from benchmark.tasks import TASKS
    from collectors.oracle import run_oracle

    out = {}
    for task in TASKS.names():
        for hand in TASKS.get(task).hands:
            env = E.make(task, hand=hand, render=False)
            t = time.perf_counter()
            res = run_oracle(env, 0)
            wall = time.perf_counter() - t
            out[f"{task}/{hand}"] = {"sim_s": res.duration_s, "wall_s": wall, "real_time_factor": res.duration_s / wall,
                                    "target": 10.0, "success": res.success}
    return out


def _optional(load: Callable[[], Callable[[], dict]], what: str) -> Callable[[], dict]:
    """A probe whose package may be missing: ``load()`` imports and returns the probe function."""
    def run():
        try:
            fn = load()
        except ImportError as exc:
            return {"skipped": f"{what} not available: {exc}"}
        return fn()
    return run


def _inpainters():
    from benchmark.preprocess.perf import perf_inpainters
    return perf_inpainters


def _retargeting():
    from retargeting.perf import perf_retargeting
    return perf_retargeting


def _policy():
    from policies.perf import perf_policy
    return perf_policy


def _collection():
    from collectors.perf import perf_collection
    return perf_collection


def _executors():
    from benchmark.app.pipeline.perf import perf_executors
    return perf_executors


PROBES["inpainters"] = _optional(_inpainters, "inpainting")
PROBES["retargeting"] = _optional(_retargeting, "retargeting")
PROBES["policy"] = _optional(_policy, "policies")
PROBES["collection"] = _optional(_collection, "collectors")
PROBES["executors"] = _optional(_executors, "executors")


def run_probes(names: list[str] | None = None, log=print) -> dict:
    import os

    out = {}
    for name in names or list(PROBES):
        if name not in PROBES:
            raise ValueError(f"unknown perf probe {name!r}; valid: {', '.join(PROBES)}")
        log(f"[perf] {name} ...")
        t = time.perf_counter()
        try:
            out[name] = PROBES[name]()
        except Exception as exc:  # noqa: BLE001 - a failing probe is reported, the others still run
            out[name] = {"error": f"{type(exc).__name__}: {exc}"}
        out[name]["_probe_s"] = time.perf_counter() - t
    from benchmark.provenance import provenance

    out["_machine"] = {"cpus": os.cpu_count(), **provenance()}
    return out
