"""The Ray executor on a local cluster: same results as the local executor, killed workers
retried by Ray, runs resumable across executors. Skipped only when Ray is not installed."""

from __future__ import annotations

import json
import sys

import pytest

from benchmark.app.pipeline.executors import LocalExecutor
from benchmark.app.pipeline.jobs import Job, JobStore

ds = sys.modules["kinedex_pipeline_test_stages"]
pytestmark = pytest.mark.xdist_group("ray")


ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'kinedex-bench[ray]')")
from benchmark.app.pipeline.ray_executor import RayBackend, RayExecutor, ray_cluster  # noqa: E402


def _committed(run, jobs):
    """Each job's result.json (less its timing, which differs by nature) and output file."""
    store = JobStore(run)
    out = {}
    for j in jobs:
        rec = store.result(j)
        assert rec.pop("timing")["wall_s"] >= 0
        out[j.id] = (rec, (store.out_dir(j) / "out.txt").read_text())
    return out


@pytest.fixture(scope="module")
def cluster():
    with ray_cluster(2, object_store_memory=100 * 2**20, log_to_driver=False) as r:
        yield r


def test_ray_gives_the_local_executors_results(cluster, tmp_path):
    ray_run, local_run = tmp_path / "ray", tmp_path / "local"
    local = LocalExecutor(workers=2).run(str(local_run), ds.diamond(tmp_path, meet=True), progress=False)
    on_ray = RayExecutor().run(str(ray_run), ds.diamond(tmp_path, meet=True), progress=False)
    assert ray.is_initialized(), "a cluster the executor did not start is left running"
    assert not on_ray.failed and on_ray.reused == 0 and on_ray.done == local.done
    assert on_ray.done["b"]["met"] and on_ray.done["c"]["met"], "b and c ran at once on the 2-CPU cluster"
    assert ds.started(tmp_path).count("d") == 2
    jobs = ds.diamond(tmp_path, meet=True)
    assert _committed(ray_run, jobs) == _committed(local_run, jobs), "same result.json and outputs"


def test_killed_worker_is_retried_by_ray_and_failures_skip_dependents(cluster, tmp_path):
    flag = tmp_path / "flag"
    flag.touch()
    jobs = ds.graph(ds.job("a", tmp_path, 1),
                    ds.job("k", tmp_path, 2, ("a",), kind="t_die_once", marker=str(tmp_path / "marker")),
                    ds.job("bad", tmp_path, 3, ("a",), kind="t_fail", flag=str(flag)),
                    ds.job("after_bad", tmp_path, 4, ("bad",)), ds.job("d", tmp_path, 5, ("k",)))
    out = RayExecutor(max_retries=2).run(str(tmp_path / "run"), jobs, progress=False)
    assert (tmp_path / "marker").exists(), "the job was killed once"
    assert set(out.done) == {"a", "k", "d"} and out.done["k"]["resumed"] is True
    assert out.done["d"]["value"] == 2 + 1 + 5
    assert set(out.failed) == {"bad"} and "boom in bad" in out.failed["bad"]
    assert set(out.skipped) == {"after_bad"}
    assert ds.started(tmp_path).count("k") == 2 and ds.started(tmp_path).count("bad") == 1
    assert not JobStore(tmp_path / "run").work_dir(jobs[1]).exists(), "the retry committed the killed job"


def test_a_job_that_always_kills_its_worker_fails_after_max_retries(cluster, tmp_path):
    jobs = ds.graph(ds.job("k", tmp_path, 1, kind="t_die_once", marker=str(tmp_path / "m"), always=True),
                    ds.job("after", tmp_path, 2, ("k",)), ds.job("other", tmp_path, 3))
    out = RayExecutor(max_retries=1).run(str(tmp_path / "run"), jobs, progress=False)
    assert set(out.failed) == {"k"} and "after 1 retries" in out.failed["k"]
    assert set(out.skipped) == {"after"} and set(out.done) == {"other"}
    assert ds.started(tmp_path).count("k") == 2


def test_a_run_started_on_ray_is_finished_locally_reusing_rays_outputs(cluster, tmp_path):
    run = tmp_path / "run"
    first = [j for j in ds.diamond(tmp_path) if j.id in ("a", "b")]
    on_ray = RayExecutor().run(str(run), first, progress=False)
    assert set(on_ray.done) == {"a", "b"}
    local = LocalExecutor(workers=2).run(str(run), ds.diamond(tmp_path), progress=False)
    assert local.reused == 2 and not local.failed and local.done["d"]["value"] == 11
    assert sorted(ds.started(tmp_path)) == ["a", "b", "c", "d"], "a and b ran once, on Ray"
    back = RayExecutor().run(str(run), ds.diamond(tmp_path), progress=False)   # and back: all reused
    assert back.reused == 4 and back.done == local.done


def test_task_resources(cluster):
    b = RayBackend("/tmp/unused")
    assert b.has_gpu is False and b.max_node_cpus == 2
    train = Job("t", "train", {}, resources={"cpu": 1, "gpu": 1})
    assert b.options(train)["num_gpus"] == 0, "no GPU asked for on a cluster without GPUs"
    b.has_gpu = True
    assert b.options(train)["num_gpus"] == 1 and b.options(train)["num_cpus"] == 1
    assert b.options(Job("c", "collect", {}, resources={"cpu": 8}))["num_cpus"] == 2, "clamped to the largest node"
    assert b.options(train)["max_retries"] == 2 and b.options(train)["retry_exceptions"] is False
    json.dumps(b.options(train))


def test_smoke_profile_on_ray_gives_the_local_trials_table(cluster, tmp_path):
    """The real benchmark (smoke profile: collect, preprocess, quality, train, eval on both
    studies) on the 2-CPU Ray cluster and on the local executor: same seeds, same trials table."""
    import pandas as pd

    from benchmark.app.pipeline import run_bench

    quiet = dict(progress=False, log=lambda m: None)
    on_ray = run_bench("smoke", out=tmp_path / "ray", executor=RayExecutor(), **quiet)
    local = run_bench("smoke", out=tmp_path / "local", executor=LocalExecutor(workers=2), **quiet)
    assert on_ray["failed"] == local["failed"] == 0 and on_ray["done"] == local["done"] == on_ray["jobs"]

    def trials(run):
        t = pd.read_csv(run / "results" / "trials.csv").drop(columns=["duration_s"])
        return t.sort_values("trial_id").reset_index(drop=True)

    ray_t, local_t = trials(tmp_path / "ray"), trials(tmp_path / "local")
    assert len(ray_t) > 0 and {"collection", "policy"} <= set(ray_t.study)
    # every attempt's compute cost is measured, not a result: recorded on both, equal on neither
    coll = ray_t.study == "collection"
    assert (ray_t.loc[coll, "cpu_s"] > 0).all() and (local_t.loc[coll, "cpu_s"] > 0).all()
    pd.testing.assert_frame_equal(ray_t.drop(columns="cpu_s"), local_t.drop(columns="cpu_s"))
