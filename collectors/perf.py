"""Collection throughput: simulated demonstration seconds per wall-clock second, with rendering
(both cameras, operator masks) at the policy rate, for the kinesthetic and teleop collectors on
one task; the bare simulator (mj_step of the same number of physics steps) in the same run as
the reference, and the shares of an attempt's time spent rendering, in the physics and in the
rest (the operator model and the interface). Retargeting timings are measured by
:func:`retargeting.perf.perf_retargeting`."""

from __future__ import annotations

import time


def perf_collection(task: str | None = None, hand: str = "inspire", seconds: float = 6.0, seed: int = 0,
                    height: int = 96, width: int = 128) -> dict:
    import mujoco

    from benchmark.tasks import TASKS

    from . import COLLECTORS, make_collection_env, make_collector

    task = task or ("bottle_picking" if "bottle_picking" in TASKS else "free_object")
    out: dict = {"task": task, "hand": hand, "resolution": f"{height}x{width}", "attempt_cap_s": seconds}
    for name in ("kinesthetic", "teleop"):
        if name not in COLLECTORS:
            out[name] = {"skipped": "not registered"}
            continue
        c = make_collector(name, max_demo_s=seconds)
        env = make_collection_env(c, task, hand, height, width)
        c.collect(env, task, seed)                     # warm-up: renderer, tables, caches
        render = _time_rendering(env.world.cameras)
        t = time.perf_counter()
        ep = c.collect(env, task, seed)
        wall = time.perf_counter() - t
        sim = float(ep.meta["duration_s"])
        w = env.world
        d = mujoco.MjData(w.model)
        d.qpos[:] = ep.data["qpos"][0]
        n = int(round(sim / w.model.opt.timestep))
        t = time.perf_counter()
        mujoco.mj_step(w.model, d, nstep=n)
        bare = time.perf_counter() - t
        out[name] = {"sim_s": sim, "wall_s": wall, "demo_s_per_wall_s": sim / wall, "frames": len(ep.data["time"]),
                     "ms_per_frame": 1e3 * wall / len(ep.data["time"]), "bare_mj_step_s": bare,
                     "ratio_vs_bare_physics": wall / max(bare, 1e-9), "target_demo_s_per_wall_s": 2.0,
                     # where an attempt's time goes: rendering (both cameras and the operator masks),
                     # the physics (the bare mj_step of the same steps), the rest (the operator
                     # model, the interface, tactile sensing, recording)
                     "share_rendering": render[0] / wall, "share_physics": bare / wall,
                     "share_rest": 1.0 - (render[0] + bare) / wall}
        env.close()
    return out


def _time_rendering(cams) -> list[float]:
    """Wrap ``cams``' render calls (instance attributes over the methods) to sum their wall
    seconds into the returned one-element list."""
    spent = [0.0]
    for name in ("rgb", "segmentation"):
        fn = getattr(cams, name)

        def timed(*a, _fn=fn, **k):
            t = time.perf_counter()
            try:
                return _fn(*a, **k)
            finally:
                spent[0] += time.perf_counter() - t
        setattr(cams, name, timed)
    return spent


__all__ = ["perf_collection"]
