"""Executors run a keyed job graph: ``Executor.run(run_dir, jobs, progress) -> RunOutcome``.

There is one scheduler (:func:`schedule`): it reuses committed jobs, starts every job whose
dependencies are done, marks the dependents of a failed job skipped while the rest goes on, and
retries a job whose worker died (killed, out of memory) up to a bound. Where jobs run is a
:class:`Backend`: worker processes on this machine (:class:`LocalExecutor`) or Ray tasks on a
cluster (:class:`benchmark.app.pipeline.ray_executor.RayExecutor`). Both write into the same
content-addressed run directory, so a run started with one can be finished with the other.
"""

from __future__ import annotations

import multiprocessing as mp
import multiprocessing.connection as mpc
import os
import signal
import sys
import time
import traceback
from collections import Counter
from dataclasses import dataclass, field

from tqdm import tqdm

from . import stages  # noqa: F401  (registers the package's stages in the driver and in every worker)
from .jobs import Job, JobStore, assign_keys, run_job, stage_source


@dataclass
class RunOutcome:
    done: dict[str, dict] = field(default_factory=dict)       # job id -> result
    failed: dict[str, str] = field(default_factory=dict)      # job id -> error text
    skipped: dict[str, str] = field(default_factory=dict)     # job id -> why (a dependency failed)
    reused: int = 0
    wall_s: float = 0.0
    retried: dict[str, int] = field(default_factory=dict)     # job id -> worker deaths survived (local executor)


def _worker_init(threads: int) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ["OMP_NUM_THREADS"] = str(threads)   # torch, numpy read it when they are first imported
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(threads)


def _run_in_worker(run_dir: str, job: Job, inputs: dict, source: tuple | None = None) -> dict:
    """Run one job; a Python exception becomes ``{"ok": False, "error": ...}`` (deterministic
    failure, not retried). Only the death of the process itself is retried."""
    try:
        return {"ok": True, "result": run_job(run_dir, job, inputs, source)}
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

    def note(self, job: Job, status: str) -> None:
        """A status change that does not finish the job (a retry)."""
        if self.tty:
            self.bars[job.kind].set_postfix_str(f"{job.id} {status}")
        else:
            print(f"[{sum(self.finished.values())}/{self.total}] {job.kind:10s} {job.id} {status}", file=sys.stderr,
                  flush=True)

    def close(self) -> None:
        for b in self.bars.values():
            b.close()


class Backend:
    """Where the scheduler's jobs run. ``submit`` starts one job; ``wait`` blocks until at least one
    submitted job finished and returns ``[(job id, outcome)]`` with outcome ``{"ok": True, "result"}``,
    ``{"ok": False, "error"}`` (the job raised) or ``{"ok": False, "error", "lost": True}`` (its
    worker died)."""

    #: most jobs in flight at once
    capacity: int = 1
    #: whether the scheduler resubmits jobs whose worker died (False: the backend retried already)
    retries_lost: bool = True

    def start(self, n_jobs: int) -> None:
        """Called once before the first submit, with the number of jobs left to run."""

    def submit(self, job: Job, inputs: dict) -> None:
        raise NotImplementedError

    def wait(self) -> list[tuple[str, dict]]:
        raise NotImplementedError

    def close(self) -> None:
        """Stop whatever still runs (also called on errors and KeyboardInterrupt)."""


def schedule(run_dir: str, jobs: list[Job], backend: Backend, progress: bool | None = None,
             max_retries: int = 2) -> RunOutcome:
    """Run ``jobs`` on ``backend`` in dependency order; see the module docstring."""
    t0 = time.perf_counter()
    if any(not j.key for j in jobs):
        assign_keys(jobs)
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
    running: set[str] = set()
    lost: Counter = Counter()
    try:
        if pending:
            backend.start(len(pending))
        while pending or running:
            for jid, j in list(pending.items()):
                bad = [d for d in j.deps if d in out.failed or d in out.skipped]
                if bad:
                    out.skipped[jid] = "dependency failed: " + ", ".join(bad)
                    pending.pop(jid)
                    bar.update(j, "skipped")
                elif all(d in out.done for d in j.deps) and len(running) < backend.capacity:
                    inputs = {d: {"dir": str(store.out_dir(by_id[d])), "result": out.done[d]} for d in j.deps}
                    backend.submit(j, inputs)
                    running.add(jid)
                    pending.pop(jid)
            if not running:
                if pending:  # nothing can start: only possible with unmet, non-failed deps
                    raise RuntimeError(f"jobs cannot be scheduled: {sorted(pending)[:5]}")
                break
            for jid, r in backend.wait():
                running.discard(jid)
                j = by_id[jid]
                if r["ok"]:
                    out.done[jid] = r["result"]
                    bar.update(j, "done")
                elif r.get("lost") and backend.retries_lost and lost[jid] < max_retries:
                    lost[jid] += 1
                    out.retried[jid] = lost[jid]
                    pending[jid] = j        # resubmitted on the next pass; its .work folder is kept
                    bar.note(j, f"worker died, retry {lost[jid]}/{max_retries}")
                else:
                    if r.get("lost") and backend.retries_lost:
                        r = {**r, "error": f"{r['error']} (after {lost[jid]} retries)"}
                    out.failed[jid] = r["error"]
                    bar.update(j, "FAILED")
    finally:
        try:
            backend.close()
        finally:
            bar.close()
    out.wall_s = time.perf_counter() - t0
    return out


def describe_exit(code: int | None) -> str:
    if code is None:
        return "exit status unknown"
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        hint = " - killed, e.g. by the out-of-memory killer" if -code == signal.SIGKILL else ""
        return f"{name}{hint}"
    return f"exit code {code}"


def _exit_when_orphaned(parent: int, period_s: float = 0.5) -> None:
    """Daemon thread of a worker: if the scheduler dies without stopping it (SIGKILL, a crash),
    exit at once instead of finishing the current job for nobody; the job's ``.work`` folder stays
    and the next run resumes it."""
    import threading

    def watch():
        while True:
            time.sleep(period_s)
            if os.getppid() != parent:
                os._exit(3)

    threading.Thread(target=watch, name="orphan-watchdog", daemon=True).start()


def _worker_main(conn, threads: int, parent: int | None = None) -> None:
    """A local worker process: runs the jobs it is sent, one at a time, until told to stop."""
    _worker_init(threads)
    if parent is not None:
        _exit_when_orphaned(parent)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):   # the scheduler is gone
            return
        if msg is None:
            return
        r = _run_in_worker(*msg)
        try:
            conn.send(r)
        except (BrokenPipeError, EOFError, ConnectionError):   # the scheduler is gone
            return
        except Exception as exc:  # noqa: BLE001 - an unpicklable result
            conn.send({"ok": False, "error": f"result could not be sent back: {type(exc).__name__}: {exc}"})


class _Worker:
    def __init__(self, ctx, threads: int):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, threads, os.getpid()), name="kinedex-worker")
        self.proc.start()
        child.close()
        self.job: Job | None = None

    def stop(self, force: bool = False) -> None:
        if not force and self.proc.is_alive():
            try:
                self.conn.send(None)
            except OSError:
                pass
            self.proc.join(timeout=5)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(timeout=5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


class ProcessBackend(Backend):
    """``workers`` long-lived worker processes, one job each at a time. A worker that dies takes
    only its own job with it: that job is reported lost and a fresh process replaces the worker,
    the other workers keep going."""

    def __init__(self, run_dir: str, workers: int, start_method: str = "spawn"):
        self.run_dir = run_dir
        self.capacity = workers
        self.ctx = mp.get_context(start_method)
        self.threads = max(1, (os.cpu_count() or 1) // workers)
        self.workers: list[_Worker] = []

    def start(self, n_jobs: int) -> None:   # start the workers now: they boot while the first jobs run
        while len(self.workers) < min(self.capacity, n_jobs):
            self.workers.append(_Worker(self.ctx, self.threads))

    def submit(self, job: Job, inputs: dict) -> None:
        for w in [w for w in self.workers if w.job is None and not w.proc.is_alive()]:
            w.stop(force=True)                      # died while idle
            self.workers.remove(w)
        idle = [w for w in self.workers if w.job is None]
        if idle:
            w = idle[0]
        else:
            w = _Worker(self.ctx, self.threads)
            self.workers.append(w)
        w.job = job
        try:
            w.conn.send((self.run_dir, job, inputs, stage_source(job.kind)))
        except OSError:   # it died just now: wait() reports the job lost through the sentinel
            pass

    def wait(self) -> list[tuple[str, dict]]:
        busy = [w for w in self.workers if w.job is not None]
        ready = set(mpc.wait([w.conn for w in busy] + [w.proc.sentinel for w in busy]))
        done = []
        for w in busy:
            if w.conn not in ready and w.proc.sentinel not in ready:
                continue
            r = None
            try:
                if w.conn.poll():
                    r = w.conn.recv()
            except (EOFError, OSError):
                r = None
            if r is None:
                if w.proc.is_alive() and w.proc.sentinel not in ready:
                    continue   # readable but nothing complete yet
                w.proc.join(timeout=5)
                r = {"ok": False, "lost": True,
                     "error": f"worker process died while running the job ({describe_exit(w.proc.exitcode)})"}
                w.stop(force=True)
                self.workers.remove(w)
            done.append((w.job.id, r))
            w.job = None
        return done

    def close(self) -> None:
        for w in self.workers:
            w.stop(force=w.job is not None)
        self.workers = []


class Executor:
    name = "base"

    def run(self, run_dir: str, jobs: list[Job], progress: bool | None = None) -> RunOutcome:
        raise NotImplementedError


class LocalExecutor(Executor):
    """Runs ready jobs in ``workers`` processes (default: the machine's cores); jobs whose outputs
    exist are reused without running. A job whose worker process dies is rerun in a fresh process,
    at most ``max_retries`` times."""

    name = "local"

    def __init__(self, workers: int | None = None, start_method: str = "spawn", max_retries: int = 2):
        self.workers = max(1, workers or os.cpu_count() or 1)
        self.start_method = start_method
        self.max_retries = max_retries

    def run(self, run_dir: str, jobs: list[Job], progress: bool | None = None) -> RunOutcome:
        backend = ProcessBackend(str(run_dir), self.workers, self.start_method)
        return schedule(str(run_dir), jobs, backend, progress, self.max_retries)


EXECUTORS = {"local": LocalExecutor}
