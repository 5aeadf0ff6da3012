"""Run the benchmark's job graph on a Ray cluster: ``kinedex-bench bench --executor ray --address auto``.

The scheduler is the local executor's (:func:`benchmark.app.pipeline.executors.schedule`); only where the
jobs run differs. Every ready job becomes a Ray task asking for ``num_cpus = job.resources["cpu"]``
and, when the cluster has GPUs, ``num_gpus = job.resources["gpu"]`` (training). A task whose worker
dies (killed, out of memory, node lost) is retried by Ray up to ``max_retries`` times; a task whose
stage raises is not retried: it is reported failed and its dependents skipped.

Tasks write into the same content-addressed run directory as the local executor, so the run
directory must be on a filesystem every node sees at the same absolute path, and every node needs
this project installed (same version) in the Python environment Ray runs. A run started on Ray can
be finished locally, or the other way round: committed jobs are reused by either.

Ray is optional (``pip install 'kinedex-bench[ray]'``); this is the only module that imports it.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time

from .executors import Backend, Executor, RunOutcome, _run_in_worker, _worker_init, schedule
from .jobs import Job, stage_source

INSTALL_HINT = "the Ray executor needs Ray: pip install 'kinedex-bench[ray]' (or pip install 'ray>=2.9')"


def import_ray():
    """``ray``, or an ImportError saying how to install it."""
    try:
        import ray
    except ImportError as exc:
        raise ImportError(f"{INSTALL_HINT} ({exc})") from exc
    return ray


def _ray_task(run_dir: str, job: Job, inputs: dict, source: tuple | None, threads: int) -> dict:
    _worker_init(threads)
    return _run_in_worker(run_dir, job, inputs, source)


_REMOTE = None


def _remote():
    global _REMOTE
    if _REMOTE is None:
        _REMOTE = import_ray().remote(_ray_task)
    return _REMOTE


@contextlib.contextmanager
def ray_cluster(num_cpus: int, **init_kw):
    """A throwaway local Ray cluster of ``num_cpus`` CPUs for this process (tests, perf probes);
    a :class:`RayExecutor` run inside it uses it and leaves it running."""
    ray = import_ray()
    init_kw.setdefault("include_dashboard", False)
    ray.init(num_cpus=num_cpus, **init_kw)
    try:
        yield ray
    finally:
        ray.shutdown()


class RayBackend(Backend):
    """Each submitted job is a Ray task; Ray queues them by resources, so everything ready is
    submitted at once. Lost workers are retried by Ray itself (``max_retries``)."""

    capacity = sys.maxsize
    retries_lost = False

    def __init__(self, run_dir: str, max_retries: int = 2):
        self.ray = import_ray()
        self.run_dir = run_dir
        self.max_retries = max_retries
        res = self.ray.cluster_resources()
        self.has_gpu = res.get("GPU", 0) > 0
        nodes = [n for n in self.ray.nodes() if n.get("Alive")]
        self.max_node_cpus = max((n.get("Resources", {}).get("CPU", 0) for n in nodes), default=0) or res.get("CPU", 1)
        self.refs: dict = {}   # ObjectRef -> job id

    def options(self, job: Job) -> dict:
        """The Ray task options of ``job``."""
        cpu = float(job.resources.get("cpu", 1))
        if cpu > self.max_node_cpus:   # would never be scheduled: give it a whole node instead
            print(f"kinedex-bench: job {job.id} asks for {cpu:g} CPUs, the largest node has "
                  f"{self.max_node_cpus:g}: using that", file=sys.stderr)
            cpu = self.max_node_cpus
        gpu = float(job.resources.get("gpu", 0)) if self.has_gpu else 0.0
        return {"num_cpus": cpu, "num_gpus": gpu, "max_retries": self.max_retries, "retry_exceptions": False,
                "name": f"{job.kind}:{job.id}"}

    def submit(self, job: Job, inputs: dict) -> None:
        opts = self.options(job)
        threads = max(1, int(opts["num_cpus"]))
        ref = _remote().options(**opts).remote(self.run_dir, job, inputs, stage_source(job.kind), threads)
        self.refs[ref] = job.id

    def wait(self) -> list[tuple[str, dict]]:
        ray = self.ray
        refs = list(self.refs)
        ready, rest = ray.wait(refs, num_returns=1)
        if rest:   # collect whatever else finished meanwhile
            more, _ = ray.wait(rest, num_returns=len(rest), timeout=0)
            ready += more
        done = []
        for ref in ready:
            jid = self.refs.pop(ref)
            try:
                r = ray.get(ref)
            except ray.exceptions.RayTaskError as exc:   # the task wrapper itself raised
                r = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
            except ray.exceptions.RayError as exc:      # worker or node died more than max_retries times
                r = {"ok": False, "lost": True,
                     "error": f"Ray worker lost (after {self.max_retries} retries): {type(exc).__name__}: {exc}"}
            done.append((jid, r))
        return done

    def close(self) -> None:
        for ref in list(self.refs):
            with contextlib.suppress(Exception):
                self.ray.cancel(ref, force=True)
        self.refs = {}


class RayExecutor(Executor):
    """Runs ready jobs as Ray tasks. ``address``: an existing cluster (``"auto"`` for the one this
    machine belongs to, or ``HOST:PORT``); without it, a local cluster of ``workers`` CPUs (default:
    the machine's cores) is started for the run and stopped after it. If this process is connected
    to Ray already (``ray.init`` was called), that cluster is used and left as it is."""

    name = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None, max_retries: int = 2):
        import_ray()   # fail now, with the install hint, rather than after planning
        self.address = address
        self.max_retries = max_retries
        self.num_cpus = workers
        self.workers: int | str = (workers or os.cpu_count() or 1) if address is None else "cluster"
        self.connect_s = 0.0

    def _connect(self) -> bool:
        """Connect (or start a local cluster); True if this call did so and must disconnect after."""
        ray = import_ray()
        if ray.is_initialized():
            return False
        t = time.perf_counter()
        if self.address:
            ray.init(address=self.address)
        else:
            ray.init(num_cpus=self.num_cpus or os.cpu_count() or 1, include_dashboard=False)
        self.connect_s = time.perf_counter() - t
        return True

    def run(self, run_dir: str, jobs: list[Job], progress: bool | None = None) -> RunOutcome:
        t = time.perf_counter()
        run_dir = os.path.abspath(run_dir)   # Ray workers do not share this process's working directory
        started = self._connect()
        try:
            cpus = import_ray().cluster_resources().get("CPU", 0)
            if self.workers == "cluster":
                self.workers = int(cpus)
            out = schedule(run_dir, jobs, RayBackend(run_dir, self.max_retries), progress, max_retries=0)
        finally:
            if started:   # ours: a local cluster is stopped, a remote one only disconnected from
                import_ray().shutdown()
        out.wall_s = time.perf_counter() - t
        return out
