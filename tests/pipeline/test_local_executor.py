"""The local process executor: dependency order, reuse, failures, and workers that die."""

from __future__ import annotations

import sys

import pytest

from benchmark.app.pipeline.executors import LocalExecutor
from benchmark.app.pipeline.jobs import JobStore

ds = sys.modules["kinedex_pipeline_test_stages"]
pytestmark = pytest.mark.xdist_group("executors")


def _intervals(log):
    t = {}
    for name, event, when, _ in ds.calls(log):
        t.setdefault(name, {})[event] = when
    return t


def test_diamond_runs_in_dependency_order_on_two_workers_and_a_rerun_reuses_everything(tmp_path):
    jobs = ds.diamond(tmp_path, meet=True)
    out = LocalExecutor(workers=2).run(str(tmp_path / "run"), jobs, progress=False)
    assert not out.failed and not out.skipped and out.reused == 0
    assert {k: v["value"] for k, v in out.done.items()} == {"a": 1, "b": 3, "c": 4, "d": 11}
    assert out.done["d"]["inputs"] == ["b", "c"]
    assert out.done["b"]["met"] and out.done["c"]["met"], "b and c ran side by side on the two workers"
    t = _intervals(tmp_path)
    for job in jobs:
        for dep in job.deps:
            assert t[dep]["end"] < t[job.id]["start"], f"{job.id} started before its dependency {dep} ended"
    pids = {pid for *_, pid in ds.calls(tmp_path)}
    assert len(pids) == 2, "two long-lived workers"

    n_calls = len(ds.calls(tmp_path))
    again = LocalExecutor(workers=2).run(str(tmp_path / "run"), ds.diamond(tmp_path, meet=True), progress=False)
    assert again.reused == 4 and again.done == out.done
    assert len(ds.calls(tmp_path)) == n_calls, "nothing ran again"


def test_a_failing_job_skips_its_dependents_and_the_rest_finishes(tmp_path):
    flag = tmp_path / "flag"
    flag.touch()
    jobs = ds.graph(ds.job("a", tmp_path, 1), ds.job("bad", tmp_path, 2, ("a",), kind="t_fail", flag=str(flag)),
                    ds.job("c", tmp_path, 3, ("a",)), ds.job("d", tmp_path, 4, ("bad", "c")),
                    ds.job("e", tmp_path, 5, ("d",)), ds.job("f", tmp_path, 6), ds.job("g", tmp_path, 7, ("f",)))
    run = tmp_path / "run"
    out = LocalExecutor(workers=2).run(str(run), jobs, progress=False)
    assert set(out.failed) == {"bad"} and "ValueError: boom in bad" in out.failed["bad"]
    assert set(out.skipped) == {"d", "e"} and "bad" in out.skipped["d"]
    assert set(out.done) == {"a", "c", "f", "g"}
    assert not out.retried, "a raising job is not retried"
    assert ds.started(tmp_path).count("bad") == 1
    store = JobStore(run)
    assert not store.out_dir(jobs[1]).exists()

    flag.unlink()   # fixed: the rerun runs only what is missing
    again = LocalExecutor(workers=2).run(str(run), jobs, progress=False)
    assert not again.failed and not again.skipped and again.reused == 4 and len(again.done) == 7
    assert sorted(ds.started(tmp_path)[-3:]) == ["bad", "d", "e"]


def test_a_killed_worker_is_retried_alone_and_the_run_completes(tmp_path):
    marker = tmp_path / "marker"
    jobs = ds.graph(ds.job("a", tmp_path, 1), ds.job("k", tmp_path, 2, ("a",), kind="t_die_once", marker=str(marker)),
                    ds.job("slow", tmp_path, 3, ("a",), sleep=0.5), ds.job("d", tmp_path, 4, ("k", "slow")))
    out = LocalExecutor(workers=2).run(str(tmp_path / "run"), jobs, progress=False)
    assert marker.exists(), "the job was killed once"
    assert not out.failed and not out.skipped, out.failed
    assert out.retried == {"k": 1}, "only the killed job is retried"
    assert out.done["k"]["resumed"] is True, "the retry found the .work folder the killed attempt left"
    assert out.done["d"]["value"] == 2 + 1 + 3 + 1 + 4
    assert ds.started(tmp_path).count("slow") == 1, "the job on the other worker was not disturbed"
    assert not list((tmp_path / "run" / "jobs").glob("*/*.work"))


def test_a_job_that_always_kills_its_worker_fails_after_the_retry_bound(tmp_path):
    jobs = ds.graph(ds.job("k", tmp_path, 1, kind="t_die_once", marker=str(tmp_path / "m"), always=True),
                    ds.job("after", tmp_path, 2, ("k",)), ds.job("other", tmp_path, 3))
    out = LocalExecutor(workers=2, max_retries=1).run(str(tmp_path / "run"), jobs, progress=False)
    assert set(out.failed) == {"k"} and "SIGKILL" in out.failed["k"] and "after 1 retries" in out.failed["k"]
    assert set(out.skipped) == {"after"} and set(out.done) == {"other"}
    assert ds.started(tmp_path).count("k") == 2


def test_workers_exit_when_the_scheduler_is_killed(tmp_path):
    """SIGKILL of the scheduler alone (no process group): its worker stops its job at once rather
    than finishing it for nobody; the job's work folder stays for the next run."""
    import os
    import signal
    import subprocess
    import time
    from pathlib import Path

    script = f"""
import importlib.util, sys
spec = importlib.util.spec_from_file_location("kinedex_pipeline_test_stages", {str(Path(ds.__file__))!r})
ds = importlib.util.module_from_spec(spec); sys.modules[spec.name] = ds; spec.loader.exec_module(ds)
from pathlib import Path
from benchmark.app.pipeline.executors import LocalExecutor
jobs = ds.graph(ds.job("long", Path({str(tmp_path)!r}), 1, sleep=60))
LocalExecutor(workers=1).run({str(tmp_path / "run")!r}, jobs, progress=False)
"""
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True)
    t = time.time()
    while not ds.started(tmp_path) and time.time() - t < 60:
        time.sleep(0.1)
    assert ds.started(tmp_path) == ["long"], "the job never started"
    worker = ds.calls(tmp_path)[0][3]
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    t = time.time()
    while time.time() - t < 10:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(worker, signal.SIGKILL)
        raise AssertionError("the orphaned worker kept running its job")
    assert list((tmp_path / "run" / "jobs").glob("*/*.work")), "the interrupted job's work folder is kept"
