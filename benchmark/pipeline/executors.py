"""Executors run a keyed job graph. The local one uses worker processes; others (Ray) plug in
behind the same interface: ``Executor.run(run_dir, jobs) -> RunOutcome``."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import sys
import time
import traceback
from collections import Counter
from dataclasses import dataclass, field

from tqdm import tqdm

from .jobs import Job, JobStore, run_job


@dataclass
class RunOutcome:
    done: dict[str, dict] = field(default_factory=dict)       # job id -> result
    failed: dict[str, str] = field(default_factory=dict)      # job id -> error text
    skipped: dict[str, str] = field(default_factory=dict)     # job id -> why (a dependency failed)
    reused: int = 0
    wall_s: float = 0.0


def _worker_init(threads: int) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ["OMP_NUM_THREADS"] = str(threads)
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:
        pass


def _run_in_worker(run_dir: str, job: Job, inputs: dict) -> dict:
    try:
        return {"ok": True, "result": run_job(run_dir, job, inputs)}
    except Exception as exc:  # noqa: BLE001 - reported per job; the run goes on
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=8)}"}


class Progress:
    """One overall bar with ETA plus a line per stage kind (plain lines when not on a terminal)."""

    def __init__(self, jobs: list[Job], enabled: bool | None = None):
        self.tty = sys.stderr.isatty() if enabled is None else enabled
        self.kinds = Counter(j.kind for j in jobs)
        self.finished: Counter = Counter()
        self.total = len(jobs)
        self.bars = {}
        if self.tty:
            self.bars["_all"] = tqdm(total=self.total, desc="benchmark", position=0, file=sys.stderr, leave=True)
            for i, (k, n) in enumerate(sorted(self.kinds.items()), start=1):
                self.bars[k] = tqdm(total=n, desc=f"  {k}", position=i, file=sys.stderr, leave=True)

    def update(self, job: Job, status: str) -> None:
        self.finished[job.kind] += 1
        if self.tty:
            self.bars["_all"].update(1)
            self.bars[job.kind].update(1)
            if status != "done":
                self.bars[job.kind].set_postfix_str(status)
        else:
            n = sum(self.finished.values())
            print(f"[{n}/{self.total}] {job.kind:10s} {job.id} {status}", file=sys.stderr, flush=True)

    def close(self) -> None:
        for b in self.bars.values():
            b.close()


class Executor:
    name = "base"

    def run(self, run_dir: str, jobs: list[Job], progress: bool | None = None) -> RunOutcome:
        raise NotImplementedError


class LocalExecutor(Executor):
    """Runs ready jobs in ``workers`` processes (default: the machine's cores); jobs whose outputs
    exist are reused without running."""

    name = "local"

    def __init__(self, workers: int | None = None, start_method: str = "spawn"):
        self.workers = max(1, workers or os.cpu_count() or 1)
        self.start_method = start_method

    def run(self, run_dir: str, jobs: list[Job], progress: bool | None = None) -> RunOutcome:
        t0 = time.perf_counter()
        store = JobStore(run_dir)
        by_id = {j.id: j for j in jobs}
        out = RunOutcome()
        bar = Progress(jobs, progress)
        pending = dict(by_id)
        for j in jobs:  # reuse finished work
            if store.is_done(j):
                out.done[j.id] = store.result(j)["result"]
                out.reused += 1
                pending.pop(j.id)
                bar.update(j, "reused")
        threads = max(1, (os.cpu_count() or 1) // self.workers)
        ctx = mp.get_context(self.start_method)
        running: dict[cf.Future, Job] = {}
        try:
            with cf.ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_worker_init,
                                        initargs=(threads,)) as pool:
                while pending or running:
                    for jid, j in list(pending.items()):
                        if any(d in out.failed or d in out.skipped for d in j.deps):
                            out.skipped[jid] = "dependency failed: " + ", ".join(
                                d for d in j.deps if d in out.failed or d in out.skipped)
                            pending.pop(jid)
                            bar.update(j, "skipped")
                        elif all(d in out.done for d in j.deps) and len(running) < self.workers:
                            inputs = {d: {"dir": str(store.out_dir(by_id[d])), "result": out.done[d]} for d in j.deps}
                            running[pool.submit(_run_in_worker, str(run_dir), j, inputs)] = j
                            pending.pop(jid)
                    if not running:
                        if pending:  # nothing can start: only possible with unmet, non-failed deps
                            raise RuntimeError(f"jobs cannot be scheduled: {sorted(pending)[:5]}")
                        break
                    finished, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
                    for fut in finished:
                        j = running.pop(fut)
                        try:
                            r = fut.result()
                        except Exception as exc:  # noqa: BLE001 - a dead worker process
                            r = {"ok": False, "error": f"worker died: {exc}"}
                        if r["ok"]:
                            out.done[j.id] = r["result"]
                            bar.update(j, "done")
                        else:
                            out.failed[j.id] = r["error"]
                            bar.update(j, "FAILED")
        finally:
            bar.close()
        out.wall_s = time.perf_counter() - t0
        return out


EXECUTORS = {"local": LocalExecutor}
