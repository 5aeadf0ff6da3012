"""End to end on the smoke profile: the run is killed during training, rerun, finishes reusing the
finished stages, and its report's numbers equal those recomputed from results.csv."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.xdist_group("pipeline")


def _wait_for(pred, timeout):
    t = time.time()
    while time.time() - t < timeout:
        if pred():
            return True
        time.sleep(0.5)
    return False


def test_smoke_bench_survives_a_kill_and_reports_what_it_ran(tmp_path):
    run = tmp_path / "run"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.Popen([sys.executable, "-m", "benchmark", "bench", "--profile", "smoke", "--out", str(run),
                             "--workers", "2"], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    started = _wait_for(lambda: any((run / "jobs" / "train").glob("*")) if (run / "jobs" / "train").exists()
                        else False, timeout=400)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert started, "training never started: " + proc.stderr.read().decode()[-2000:]
    finished_before = {p.name for p in (run / "jobs").glob("*/*") if not p.name.endswith(".work")}
    assert finished_before, "some stages must have finished before the kill"

    r = subprocess.run([sys.executable, "-m", "benchmark", "bench", "--profile", "smoke", "--out", str(run),
                        "--workers", "2", "--json"], env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    summary = json.loads(r.stdout)
    assert summary["failed"] == 0 and summary["skipped"] == 0
    assert summary["reused"] >= len(finished_before), "finished stages must be reused, not redone"
    assert not list((run / "jobs").glob("*/*.work")), "no partial outputs left behind"

    from reports.build import recompute_from_csv

    report = run / "report"
    for name in ("report.md", "report.html", "summary.json", "results.csv"):
        assert (report / name).exists(), name
    recomputed = recompute_from_csv(report / "results.csv")
    stored = json.loads((report / "summary.json").read_text())["headline"]
    assert stored == recomputed
    studies = {row.split(",")[0] for row in (run / "results" / "trials.csv").read_text().splitlines()[1:]}
    assert {"collection", "policy", "policy_state", "teleop_vs_kinesthetic", "sweep"} <= studies
    # the state self-check's oracle demos were collected with the profile's DART noise
    from benchmark.dataset import EpisodeStore

    collect_params = {d: json.loads((d / "result.json").read_text())["params"]
                      for d in (run / "jobs" / "collect").glob("*") if d.is_dir() and not d.name.endswith(".work")}
    oracle_jobs = {d: p["collector_params"] for d, p in collect_params.items() if p["collector"] == "oracle"}
    assert oracle_jobs
    for d, want in oracle_jobs.items():
        for m in EpisodeStore.open(d / "episodes.zarr").metas():
            got = m["extra"]["collector_params"]
            assert {k: got[k] for k in want} == want and want["action_noise_m"] > 0
    import pandas as pd

    timings = pd.read_csv(run / "results" / "job_timings.csv")
    assert len(timings) == summary["jobs"] and timings.wall_s.notna().all(), "every job says how long it took"
    assert (timings.wall_s >= 0).all() and timings[timings.kind == "train"].wall_s.min() > 0
    info = json.loads((run / "results" / "run_info.json").read_text())
    assert {"collect", "preprocess", "train", "eval"} <= set(info["stage_times"])
    # the run says which simulator and libraries made it, in run_info.json and in the report's header
    from benchmark.provenance import git_state, versions

    assert info["versions"] == versions() and info["git_commit"] == git_state()[0]
    assert [g["jobs"] for g in info["job_versions"]] == [summary["jobs"]], "one set of versions for every job"
    head = (report / "report.md").read_text().splitlines()[2]
    for name in ("mujoco", "pin", "placo", "torch", "numpy"):
        assert f"{name} {versions()[name]}" in head, head
    assert "WARNING" not in (report / "report.md").read_text()
    # rollouts you can watch: clips embedded in the self-contained html, which stays small
    html = (report / "report.html").read_text()
    clips = json.loads((report / "summary.json").read_text())["clips"]
    assert clips["embedded"] >= 1 and html.count('src="data:video/mp4;base64,') == clips["embedded"]
    assert (report / "report.html").stat().st_size < 20_000_000
