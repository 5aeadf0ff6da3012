"""``perf_executors``: scheduling overhead and 1 -> 2 worker speed-up of the local and Ray executors.

Overhead: a run of ``n_trivial`` independent jobs that do nothing on 2 workers; ``per_job_ms`` is
the time between the first and the last job finishing over ``n - 1`` (dispatch, the job's folder,
its commit, the result coming back: what every job pays), ``fixed_s`` the rest of the run's wall
time (starting and stopping worker processes; for Ray on an already running local cluster, whose
start is reported apart as ``cluster_start_s``).

Speed-up: ``n_busy`` CPU-bound jobs of fixed work (MuJoCo stepping, about ``busy_s`` each on this
machine, single-threaded like a collection job) on 1 and on 2 workers (Ray: a local cluster of 2
CPUs, with tasks asking for 2 CPUs or for 1), the two alternating so that both see the same load.
Two ratios tell a loaded machine from a slow executor: ``cpu_share`` (the jobs' CPU seconds over
their own wall seconds: 1 when every job had a core to itself, lower when other processes took
the cores) and ``busy_fraction`` (the jobs' wall seconds over workers x the run's wall seconds:
how much of the time the workers spent in jobs rather than starting up or waiting for the
scheduler); ``reference_pool`` is the same work on a plain ``multiprocessing`` pool, so
``speedup_vs_reference`` says how much of what the machine gives right now the executor gets
(on a shared machine with the kernel's per-session fair scheduling, autogroup, all processes of
one session share one session's slice of the cores, so a busy neighbour caps every speed-up
near 1); ``speedup_if_cores_free`` = 2 x busy_fraction(2) / busy_fraction(1) is the speed-up
the executor would give if no other process competed for the cores. Every figure is a median
over ``repeats``; the load average before and after says how busy the machine was.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from .executors import LocalExecutor
from .jobs import Job, assign_keys, stage

_XML = """<mujoco><option timestep="0.002"/><worldbody><geom type="plane" size="2 2 .1"/>
{bodies}</worldbody></mujoco>"""
_BODY = '<body pos="{x} {y} {z}"><freejoint/><geom type="box" size=".03 .04 .05" rgba="1 0 0 1"/></body>'


def _model():
    import mujoco

    bodies = "\n".join(_BODY.format(x=0.1 * (i % 4), y=0.1 * (i // 4), z=0.1 + 0.07 * i) for i in range(12))
    return mujoco.MjModel.from_xml_string(_XML.format(bodies=bodies))


def _busy(steps: int) -> float:
    import mujoco

    m = _model()
    d = mujoco.MjData(m)
    for i in range(steps):
        if i % 2000 == 0:   # drop the boxes again so that contacts keep the work up
            mujoco.mj_resetData(m, d)
        mujoco.mj_step(m, d)
    return float(d.qpos.sum())


@stage("_perf_noop")
def _noop(params: dict, inputs: dict, work: Path) -> dict:
    return {"i": params["i"], "t": time.time()}


@stage("_perf_busy")
def _busy_stage(params: dict, inputs: dict, work: Path) -> dict:
    c, t = time.process_time(), time.perf_counter()
    q = _busy(params["steps"])
    return {"i": params["i"], "qpos_sum": q, "cpu_s": time.process_time() - c, "wall_s": time.perf_counter() - t}


def _jobs(kind: str, n: int, **params) -> list[Job]:
    jobs = [Job(f"{kind}{i}", kind, {"i": i, **params}) for i in range(n)]
    assign_keys(jobs)
    return jobs


def _run(executor, jobs: list[Job]):
    with tempfile.TemporaryDirectory(prefix="kinedex-perf-") as d:
        out = executor.run(d, jobs, progress=False)
    if out.failed or len(out.done) != len(jobs):
        raise RuntimeError(f"perf run failed: {dict(list(out.failed.items())[:2])}")
    return out


def _overhead(make, n: int, repeats: int) -> dict:
    per_job, fixed = [], []
    for _ in range(repeats):
        out = _run(make(), _jobs("_perf_noop", n))
        ts = sorted(r["t"] for r in out.done.values())
        span = ts[-1] - ts[0]
        per_job.append(span / (n - 1))
        fixed.append(out.wall_s - span)
    return {"n_jobs": n, "per_job_ms": 1e3 * statistics.median(per_job), "fixed_s": statistics.median(fixed)}


def _speedup(make1, make2, busy: list[Job], repeats: int) -> dict:
    walls: dict[int, list] = {1: [], 2: []}
    share: dict[int, list] = {1: [], 2: []}
    busy_frac: dict[int, list] = {1: [], 2: []}
    for _ in range(repeats):
        for w, make in ((1, make1), (2, make2)):
            out = _run(make(), busy)
            walls[w].append(out.wall_s)
            job_wall = sum(r["wall_s"] for r in out.done.values())
            share[w].append(sum(r["cpu_s"] for r in out.done.values()) / job_wall)
            busy_frac[w].append(job_wall / (w * out.wall_s))
    med = statistics.median
    return {"busy_1_worker_s": med(walls[1]), "busy_2_workers_s": med(walls[2]),
            "speedup_1_to_2": med(walls[1]) / med(walls[2]),
            "speedup_runs": [a / b for a, b in zip(walls[1], walls[2])],
            "cpu_share_1_worker": med(share[1]), "cpu_share_2_workers": med(share[2]),
            "busy_fraction_1_worker": med(busy_frac[1]), "busy_fraction_2_workers": med(busy_frac[2]),
            # what the scheduler alone allows: the speed-up if every job had a core to itself
            "speedup_if_cores_free": 2 * med(busy_frac[2]) / med(busy_frac[1])}


def _reference(busy: list[Job], repeats: int) -> dict:
    """The same busy jobs on a plain ``multiprocessing`` pool of 1 and of 2 processes (spawned, the
    pool's start counted): the speed-up this machine gives right now, for the executors to be
    compared against."""
    import multiprocessing as mp

    steps = [j.params["steps"] for j in busy]
    walls: dict[int, list] = {1: [], 2: []}
    for _ in range(repeats):
        for w in (1, 2):
            t = time.perf_counter()
            with mp.get_context("spawn").Pool(w) as pool:
                pool.map(_busy, steps, chunksize=1)
            walls[w].append(time.perf_counter() - t)
    med = statistics.median
    return {"busy_1_worker_s": med(walls[1]), "busy_2_workers_s": med(walls[2]),
            "speedup_1_to_2": med(walls[1]) / med(walls[2])}


def _calibrate(busy_s: float) -> int:
    _busy(500)
    t = time.perf_counter()
    _busy(4000)
    return max(1000, int(4000 * busy_s / (time.perf_counter() - t)))


def perf_executors(n_trivial: int = 200, n_busy: int = 8, busy_s: float = 1.0, repeats: int = 3,
                   ray: bool = True) -> dict:
    load0 = os.getloadavg()
    steps = _calibrate(busy_s)
    busy = _jobs("_perf_busy", n_busy, steps=steps)
    res: dict = {"busy_job": {"steps": steps, "target_s": busy_s, "n_jobs": n_busy}}
    res["reference_pool"] = ref = _reference(busy, repeats)

    local = {"overhead": _overhead(lambda: LocalExecutor(workers=2), n_trivial, repeats)}
    local.update(_speedup(lambda: LocalExecutor(workers=1), lambda: LocalExecutor(workers=2), busy, repeats))
    local["speedup_vs_reference"] = local["speedup_1_to_2"] / ref["speedup_1_to_2"]
    res["local"] = local

    if ray:
        try:
            from .ray_executor import RayExecutor, import_ray, ray_cluster

            import_ray()
        except ImportError as exc:
            res["ray"] = {"skipped": str(exc)}
        else:
            kw = {"object_store_memory": 100 * 2**20, "log_to_driver": False}
            t = time.perf_counter()
            with ray_cluster(2, **kw):
                r: dict = {"cluster_start_s": time.perf_counter() - t}
                _run(RayExecutor(), _jobs("_perf_noop", 4))    # warm the workers
                r["overhead"] = _overhead(RayExecutor, n_trivial, repeats)
            # "1 worker" on Ray: the same 2-CPU cluster with every task asking for both CPUs, so that the
            # two settings can alternate (see _speedup) without restarting a cluster between runs
            with ray_cluster(2, **kw):
                _run(RayExecutor(), _jobs("_perf_noop", 4))
                r.update(_speedup(lambda: _OneAtATime(RayExecutor()), RayExecutor, busy, repeats))
            r["speedup_vs_reference"] = r["speedup_1_to_2"] / ref["speedup_1_to_2"]
            res["ray"] = r
    res["load_avg_before"] = list(load0)
    res["load_avg_after"] = list(os.getloadavg())
    res["targets"] = {"speedup_1_to_2": ">= 1.7 on 2 free cores"}
    return res


class _OneAtATime:
    """Runs ``executor`` with every job asking for all 2 CPUs of the cluster: one job at a time."""

    def __init__(self, executor):
        self.executor = executor

    def run(self, run_dir, jobs, progress=None):
        whole = [Job(j.id, j.kind, j.params, j.deps, {**j.resources, "cpu": 2}, j.tags, j.key) for j in jobs]
        return self.executor.run(run_dir, whole, progress)


if __name__ == "__main__":
    import json
    import sys

    json.dump(perf_executors(), sys.stdout, indent=1)
    print()
