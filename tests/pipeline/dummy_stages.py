"""Stages and graphs for the executor tests. ``conftest.py`` loads this file under a name that is
not importable, so every worker must find it through the stage-source mechanism of ``jobs.py``.

Every stage appends ``<id> <event> <time>`` lines to ``<params.log>/calls.log`` (one short
``O_APPEND`` write per line, atomic across processes), so tests can count and order calls."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

from benchmark.app.pipeline.jobs import Job, assign_keys, stage


def _log(params: dict, event: str) -> None:
    with open(Path(params["log"]) / "calls.log", "a") as f:
        f.write(f"{params['name']} {event} {time.time():.6f} {os.getpid()}\n")


def calls(log: Path) -> list[tuple[str, str, float, int]]:
    p = Path(log) / "calls.log"
    if not p.exists():
        return []
    return [(n, e, float(t), int(pid)) for n, e, t, pid in (ln.split() for ln in p.read_text().splitlines())]


def started(log: Path) -> list[str]:
    return [n for n, e, _, _ in calls(log) if e == "start"]


def _meet(params: dict, timeout: float = 30.0) -> bool:
    """Wait until the job named ``params["meet"]`` has started too: True only if both ran at once."""
    log = Path(params["log"])
    (log / f"{params['name']}.running").touch()
    t = time.time()
    while time.time() - t < timeout:
        if (log / f"{params['meet']}.running").exists():
            return True
        time.sleep(0.01)
    return False


def _value(params: dict, inputs: dict, work: Path) -> dict:
    for dep in inputs.values():   # the dependency's folder holds what it wrote
        assert (Path(dep["dir"]) / "out.txt").read_text() == str(dep["result"]["value"])
    time.sleep(params.get("sleep", 0))
    met = _meet(params) if params.get("meet") else None
    value = params["x"] + sum(dep["result"]["value"] for dep in inputs.values())
    (work / "out.txt").write_text(str(value))
    return {"value": value, "inputs": sorted(inputs), "met": met}


@stage("t_value")
def value(params: dict, inputs: dict, work: Path) -> dict:
    _log(params, "start")
    r = _value(params, inputs, work)
    _log(params, "end")
    return r


@stage("t_fail")
def fail(params: dict, inputs: dict, work: Path) -> dict:
    _log(params, "start")
    (work / "partial.txt").write_text("half done")
    if Path(params["flag"]).exists():
        raise ValueError(f"boom in {params['name']}")
    (work / "out.txt").write_text(str(params["x"]))
    return {"value": params["x"]}


@stage("t_die_once")
def die_once(params: dict, inputs: dict, work: Path) -> dict:
    """Killed (SIGKILL, as the OOM killer does) the first time, after leaving partial work."""
    _log(params, "start")
    partial = work / "partial.txt"
    resumed = partial.exists()
    marker = Path(params["marker"])
    if not marker.exists() or params.get("always"):
        partial.write_text("half done")
        marker.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
        time.sleep(30)
    r = _value(params, inputs, work)
    _log(params, "end")
    return {**r, "resumed": resumed}


def graph(*jobs: Job) -> list[Job]:
    assign_keys(list(jobs))
    return list(jobs)


def job(jid: str, log: Path, x: int = 1, deps: tuple[str, ...] = (), kind: str = "t_value", **params) -> Job:
    return Job(jid, kind, {"name": jid, "x": x, "log": str(log), **params}, deps=deps)


def diamond(log: Path, meet: bool = False) -> list[Job]:
    """a -> (b, c) -> d; with ``meet``, b and c each wait (up to 30 s) for the other to be running."""
    return graph(job("a", log, 1), job("b", log, 2, ("a",), meet="c" if meet else ""),
                 job("c", log, 3, ("a",), meet="b" if meet else ""), job("d", log, 4, ("b", "c")))
