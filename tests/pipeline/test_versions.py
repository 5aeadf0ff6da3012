"""Versions in job outputs, and the resume guard: a run whose finished jobs were made with other
versions of the packages that decide its numbers is refused unless the change is allowed."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from benchmark.app.pipeline.jobs import JobStore, run_job
from benchmark.app.pipeline.versions import VersionChangeError, check_resume, job_version_sets
from benchmark.provenance import TRACKED, provenance, versions
from reports.versions import header_line, mix_warning

ds = sys.modules["kinedex_pipeline_test_stages"]


def _finished(tmp_path, n=2):
    jobs = ds.graph(*[ds.job(f"j{i}", tmp_path, i) for i in range(n)])
    run = tmp_path / "run"
    for j in jobs:
        run_job(str(run), j, {})
    return JobStore(run), jobs


def _set_versions(store, job, **changed):
    p = store.out_dir(job) / "result.json"
    doc = json.loads(p.read_text())
    doc["provenance"]["versions"].update(changed)
    p.write_text(json.dumps(doc))


def test_a_finished_job_records_the_versions_and_commit_it_ran_with(tmp_path):
    store, jobs = _finished(tmp_path, 1)
    prov = store.provenance(jobs[0])
    assert prov == provenance()
    assert set(TRACKED) <= set(prov["versions"]) and prov["versions"]["mujoco"]


def test_resuming_with_the_same_versions_is_quiet(tmp_path):
    store, jobs = _finished(tmp_path)
    logged = []
    sets = check_resume(store, jobs, log=logged.append)
    assert logged == [] and len(sets) == 1 and sets[0]["jobs"] == 2


def test_resuming_with_another_mujoco_is_refused_unless_allowed(tmp_path):
    store, jobs = _finished(tmp_path)
    _set_versions(store, jobs[0], mujoco="3.9.9")
    with pytest.raises(VersionChangeError) as e:
        check_resume(store, jobs)
    msg = str(e.value)
    assert "mujoco 3.9.9" in msg and f"mujoco {versions()['mujoco']}" in msg and "--allow-version-change" in msg
    logged = []
    sets = check_resume(store, jobs, allow_change=True, log=logged.append)
    assert len(logged) == 1 and logged[0].startswith("WARNING") and "mujoco 3.9.9" in logged[0]
    assert sorted(g["jobs"] for g in sets) == [1, 1]
    assert {g["versions"]["mujoco"] for g in sets} == {"3.9.9", versions()["mujoco"]}


def test_jobs_that_recorded_no_versions_are_not_taken_for_the_same(tmp_path):
    store, jobs = _finished(tmp_path, 1)
    p = store.out_dir(jobs[0]) / "result.json"
    doc = json.loads(p.read_text())
    del doc["provenance"]
    p.write_text(json.dumps(doc))
    assert job_version_sets(store, jobs) == [{"versions": None, "jobs": 1, "kinds": {"t_value": 1},
                                              "git_commits": [], "commit_jobs": {}}]
    with pytest.raises(VersionChangeError, match="recorded no versions"):
        check_resume(store, jobs)


def test_the_report_header_names_the_versions_and_warns_about_a_mix(tmp_path):
    store, jobs = _finished(tmp_path)
    v = versions()
    info = {"profile": "smoke", "git_commit": "0123456789abcdef", "git_dirty": False, "versions": v,
            "job_versions": job_version_sets(store, jobs)}
    head = header_line(info)
    assert head.startswith("profile smoke · commit 0123456789")
    assert f"mujoco {v['mujoco']}" in head and f"torch {v['torch']}" in head and f"numpy {v['numpy']}" in head
    assert mix_warning(info) is None
    _set_versions(store, jobs[1], numpy="1.0.0")
    info["job_versions"] = job_version_sets(store, jobs)
    w = mix_warning(info)
    assert w and "mixes package versions" in w and "numpy 1.0.0" in w
    # one set of versions, but not the ones that gathered the results
    info["job_versions"] = [g for g in info["job_versions"] if g["versions"]["numpy"] == "1.0.0"]
    assert "gathered with" in mix_warning(info)


def test_bench_refuses_to_resume_a_run_made_with_other_versions(tmp_path):
    from benchmark.app.pipeline import build_plan, get_profile

    job = build_plan(get_profile("smoke")).jobs[0]
    store = JobStore(tmp_path / "run")
    out = store.out_dir(job)
    out.mkdir(parents=True)
    prov = provenance()
    prov["versions"]["mujoco"] = "3.9.9"
    (out / "result.json").write_text(json.dumps({"job": job.id, "kind": job.kind, "key": job.key, "params": {},
                                                 "result": {}, "timing": {}, "provenance": prov}))
    r = subprocess.run([sys.executable, "-m", "benchmark", "bench", "--profile", "smoke", "--out",
                        str(tmp_path / "run")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr[-2000:]
    assert "mujoco 3.9.9" in r.stderr and "--allow-version-change" in r.stderr
    assert not (tmp_path / "run" / "results").exists(), "nothing was run or written"


def test_the_report_header_names_the_commits_of_reused_jobs(tmp_path):
    """Jobs reused from another checkout are named in the header with their counts; a run whose
    jobs all ran at the commit that gathered it says nothing more."""
    store, jobs = _finished(tmp_path, 3)
    here = store.provenance(jobs[0])["git_commit"] or "f" * 40
    for j in jobs:
        p = store.out_dir(j) / "result.json"
        doc = json.loads(p.read_text())
        doc["provenance"]["git_commit"] = here
        p.write_text(json.dumps(doc))
    info = {"profile": "smoke", "git_commit": here, "git_dirty": False, "versions": versions(),
            "job_versions": job_version_sets(store, jobs)}
    assert "jobs at" not in header_line(info)
    p = store.out_dir(jobs[2]) / "result.json"
    doc = json.loads(p.read_text())
    doc["provenance"]["git_commit"] = "0123456789abcdef"
    p.write_text(json.dumps(doc))
    info["job_versions"] = job_version_sets(store, jobs)
    assert f"jobs at commit {here[:10]} (2), 0123456789 (1)" in header_line(info)
