"""Jobs: pure functions of (params, inputs) with content-hash keys and atomic outputs.

A job's key is the sha256 of its kind, its parameters, the keys of the jobs it depends on and the
pipeline's code version, so the same work is never done twice and changed inputs are never mixed
with old outputs. Each job writes into ``<run>/jobs/<kind>/<key>.work/`` and, when its function
returns, the folder is renamed to ``<key>/`` with ``result.json`` inside — a rename is atomic, so
an interrupted job leaves at most a ``.work`` folder, which a rerun reuses (training resumes from
its last checkpoint there) or clears.

Stage functions are registered with :func:`stage`; the registry also remembers the module (name and
file) each stage was defined in, and executors pass that along with every job, so a worker process
(a fresh local process or a Ray worker on another node) imports the defining module before running
a job of a kind it does not know yet. Stages defined outside the package therefore need nothing
more than living in an importable module or a ``.py`` file reachable at the same path on the
workers; the package's own stages (:mod:`benchmark.app.pipeline.stages`) are imported by the executors.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import os
import shutil
import socket
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from benchmark.provenance import provenance

#: bump when a stage's outputs change meaning; part of every key
PIPELINE_VERSION = "1"

STAGES: dict[str, Callable[..., dict]] = {}
#: job kind -> (module name, module file) where its stage function was registered
STAGE_SOURCES: dict[str, tuple[str, str | None]] = {}


def stage(kind: str):
    """Register ``fn(params, inputs, work_dir) -> dict`` as the function of jobs of ``kind``.
    ``inputs`` maps each dependency's job id to its output folder and result dict."""
    def add(fn):
        STAGES[kind] = fn
        mod = sys.modules.get(fn.__module__)
        spec = getattr(mod, "__spec__", None)   # ``python -m pkg.mod`` runs pkg.mod as __main__
        name = spec.name if fn.__module__ in ("__main__", "__mp_main__") and spec and spec.name else fn.__module__
        STAGE_SOURCES[kind] = (name, getattr(mod, "__file__", None))
        return fn
    return add


def stage_source(kind: str) -> tuple[str, str | None] | None:
    """Where the stage of ``kind`` was registered in this process, for workers to import (or None)."""
    return STAGE_SOURCES.get(kind)


def _import_source(name: str, file: str | None) -> None:
    if name not in ("__main__", "__mp_main__"):
        try:
            importlib.import_module(name)
            return
        except ModuleNotFoundError as exc:   # the module itself is not importable here (not what it imports)
            if not file or not (exc.name and (name == exc.name or name.startswith(exc.name + "."))):
                raise
    if not file:
        return
    # not importable by name here (a script, a test helper): load the file itself, under a name of
    # its own so that a script's ``if __name__ == "__main__"`` block does not run
    modname = name if name not in ("__main__", "__mp_main__") else "_kinedex_stages_main"
    spec = importlib.util.spec_from_file_location(modname, file)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load stage module {name!r} from {file}")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[modname] = mod
    spec.loader.exec_module(mod)


def load_stage(kind: str, source: tuple[str, str | None] | None = None) -> Callable[..., dict]:
    """The stage function of ``kind``, importing ``source`` (see :func:`stage_source`) when this
    process does not know it yet. (The package's own stages are registered by the executors, which
    import :mod:`benchmark.app.pipeline.stages`; this module imports no stage.)"""
    if kind not in STAGES and source:
        _import_source(*source)
    if kind not in STAGES:
        raise KeyError(f"no stage registered for job kind {kind!r}; known kinds: {', '.join(sorted(STAGES))}")
    return STAGES[kind]


def _canonical(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _canonical(v) for k, v in sorted(obj.items())}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v) for v in obj]
    if isinstance(obj, float) and obj.is_integer():
        return int(obj)
    return obj


@dataclass
class Job:
    """One unit of work. ``id`` is a readable name unique in a plan; ``key`` the content hash."""

    id: str
    kind: str
    params: dict
    deps: tuple[str, ...] = ()
    resources: dict = field(default_factory=lambda: {"cpu": 1})
    tags: dict = field(default_factory=dict)     # reporting labels (study, param, ...): not part of the key
    key: str = ""

    def compute_key(self, dep_keys: list[str]) -> str:
        blob = json.dumps({"kind": self.kind, "params": _canonical(self.params), "deps": sorted(dep_keys),
                           "version": PIPELINE_VERSION}, sort_keys=True)
        self.key = hashlib.sha256(blob.encode()).hexdigest()[:20]
        return self.key


def assign_keys(jobs: list[Job]) -> dict[str, Job]:
    """Key every job (dependencies first). Raises on unknown dependencies or cycles."""
    by_id = {j.id: j for j in jobs}
    if len(by_id) != len(jobs):
        raise ValueError("job ids must be unique")
    done: set[str] = set()
    visiting: set[str] = set()

    def visit(j: Job):
        if j.id in done:
            return
        if j.id in visiting:
            raise ValueError(f"dependency cycle at job {j.id}")
        visiting.add(j.id)
        for d in j.deps:
            if d not in by_id:
                raise ValueError(f"job {j.id} depends on unknown job {d}")
            visit(by_id[d])
        j.compute_key([by_id[d].key for d in j.deps])
        visiting.discard(j.id)
        done.add(j.id)

    for j in jobs:
        visit(j)
    return by_id


class JobStore:
    """Where job outputs live: ``<run>/jobs/<kind>/<key>/`` with ``result.json``."""

    def __init__(self, run_dir: str | Path):
        self.root = Path(run_dir) / "jobs"

    def out_dir(self, job: Job) -> Path:
        return self.root / job.kind / job.key

    def work_dir(self, job: Job) -> Path:
        return self.root / job.kind / f"{job.key}.work"

    def is_done(self, job: Job) -> bool:
        return (self.out_dir(job) / "result.json").exists()

    def result(self, job: Job) -> dict:
        return json.loads((self.out_dir(job) / "result.json").read_text())

    def provenance(self, job: Job) -> dict | None:
        """The versions and commit a finished job ran with (None for jobs made before they were recorded)."""
        return self.result(job).get("provenance")

    def commit(self, job: Job, result: dict, timing: dict | None = None, provenance: dict | None = None) -> None:
        """Move the finished work folder into place atomically. ``timing`` (wall_s, cpu_s, started,
        finished, host) and ``provenance`` (:func:`benchmark.provenance.provenance` of the process
        that ran it) are stored beside the result, not in it: results stay executor-independent."""
        work = self.work_dir(job)
        tmp = work / "result.json.tmp"
        tmp.write_text(json.dumps({"job": job.id, "kind": job.kind, "key": job.key, "params": job.params,
                                   "result": result, "timing": timing or {}, "provenance": provenance},
                                  indent=1, default=_json_default))
        os.replace(tmp, work / "result.json")
        final = self.out_dir(job)
        if final.exists():  # a concurrent duplicate finished first: keep it
            shutil.rmtree(work, ignore_errors=True)
            return
        os.replace(work, final)


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def run_job(run_dir: str, job: Job, inputs: dict[str, dict], source: tuple[str, str | None] | None = None) -> dict:
    """Execute one job in this process (used by every executor). Returns its result dict.
    ``source`` names the module defining the job's stage (see :func:`stage_source`)."""
    store = JobStore(run_dir)
    if store.is_done(job):
        return store.result(job)["result"]
    fn = load_stage(job.kind, source)
    work = store.work_dir(job)
    work.mkdir(parents=True, exist_ok=True)
    started, t0, c0 = time.time(), time.perf_counter(), time.process_time()
    result = fn(job.params, inputs, work)
    timing = {"wall_s": round(time.perf_counter() - t0, 3), "cpu_s": round(time.process_time() - c0, 3),
              "started": round(started, 3), "finished": round(time.time(), 3), "host": socket.gethostname(),
              "pid": os.getpid()}
    store.commit(job, result, timing, provenance())
    return result
