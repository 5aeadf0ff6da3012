"""Turns finished jobs into the tidy results the reports read (``<run>/results/``):
``trials.csv`` (one row per trial), ``attribution/`` (one ``attribution.json`` per task of the
attribution study), ``force_traces/``, ``inpainting_quality.csv``, ``clips.csv``
with ``clips/`` (a success and a failure clip per cell), ``job_timings.csv`` (wall and CPU seconds
per job), ``expected.json``, ``run_info.json`` (versions and commit, the versions each group of
jobs ran with, the time per stage), and ``failures.json`` for jobs that did not finish."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pandas as pd

from benchmark.provenance import provenance
from collectors.operator.timing import ACTIVITIES

from .jobs import Job, JobStore
from .versions import job_version_sets


def _tags(job: Job) -> list[dict]:
    return [job.tags] + list(job.tags.get("also", []))


#: per activity of the simulated operator, its seconds in the attempt (NaN without an operator)
TIME_COLUMNS = tuple(f"time_{a}_s" for a in ACTIVITIES)


def _times(attempt: dict) -> dict:
    """``time_<activity>_s`` of a collection attempt (NaN where it recorded none)."""
    t = attempt.get("time_by_activity") or {}
    return {f"time_{a}_s": float(t[a]) if a in t else float("nan") for a in ACTIVITIES}


def _row(study, task, hand, collector, variant, seed, success, reason, duration, param="", value=""):
    pv = f"{param}={value}/" if param else ""
    return {"study": study, "task": task, "hand": hand, "collector": collector, "variant": variant,
            "seed": int(seed), "success": bool(success), "failure_reason": "" if success else (reason or "unknown"),
            "duration_s": float(duration), "param": param, "value": value,
            "trial_id": f"{study}/{task}/{hand}/{collector}/{variant or '-'}/{pv}{seed}"}


def gather(run_dir: str | Path, jobs: list[Job], done: dict[str, dict]) -> pd.DataFrame:
    rows = []
    for j in jobs:
        if j.id not in done:
            continue
        r = done[j.id]
        if j.kind == "collect":
            for t in _tags(j):
                if t.get("study") in ("collection", "sweep", "attribution"):
                    for a in r["attempts"]:
                        if a["seed"] in j.params["seeds"]:
                            rows.append(_row(t["study"], j.params["task"], j.params["hand"], j.params["collector"], "",
                                             a["seed"], a["success"], a["failure_reason"], a["duration_s"],
                                             t.get("param", ""), t.get("value", ""))
                                        | _times(a) | {"cpu_s": float(a.get("cpu_s", float("nan")))})
        elif j.kind == "eval":
            for tr in r["trials"]:
                rows.append(_row(j.tags["study"], r["task"], r["hand"], r["collector"], r["variant"], tr["seed"],
                                 tr["success"], tr["failure_reason"], tr["duration_s"]))
    cols = ["study", "task", "hand", "collector", "variant", "seed", "success", "failure_reason", "duration_s",
            "param", "value", "trial_id", *TIME_COLUMNS, "cpu_s"]
    return pd.DataFrame(rows, columns=cols).drop_duplicates("trial_id")


CLIP_COLUMNS = ["study", "task", "hand", "collector", "variant", "seed", "success", "failure_reason", "file"]


def gather_clips(store: JobStore, jobs: list[Job], done: dict[str, dict], dest: Path) -> pd.DataFrame:
    """One success clip and one failure clip (the lowest seed of each) per collection and policy
    cell, copied to ``dest`` (``results/clips/``); the table lists them with their cell."""
    best: dict[tuple, tuple[dict, Path]] = {}
    for j in jobs:
        r = done.get(j.id)
        if not r or not r.get("clips"):
            continue
        if j.kind == "collect":
            cells = [(t["study"], j.params["task"], j.params["hand"], j.params["collector"], "")
                     for t in _tags(j) if t.get("study") == "collection"]
        elif j.kind == "eval":
            cells = [(j.tags["study"], r["task"], r["hand"], r["collector"], r["variant"])]
        else:
            continue
        for clip in r["clips"]:
            for cell in cells:
                key = (*cell, clip["success"])
                if key not in best or clip["seed"] < best[key][0]["seed"]:
                    best[key] = (clip, store.out_dir(j) / clip["file"])
    rows = []
    dest.mkdir(parents=True, exist_ok=True)
    for (study, task, hand, collector, variant, success), (clip, src) in sorted(best.items(), key=str):
        if not src.is_file():
            continue
        name = f"{study}__{task}__{hand}__{collector}__{variant or '-'}__{'success' if success else 'failure'}.mp4"
        shutil.copy(src, dest / name)
        rows.append({"study": study, "task": task, "hand": hand, "collector": collector, "variant": variant,
                     "seed": clip["seed"], "success": success, "failure_reason": clip["failure_reason"],
                     "file": f"clips/{name}"})
    return pd.DataFrame(rows, columns=CLIP_COLUMNS)


def job_timings(store: JobStore, jobs: list[Job], done: dict) -> pd.DataFrame:
    """One row per finished job: where its time went (``wall_s``, ``cpu_s``) and when it ran."""
    rows = []
    for j in jobs:
        if j.id in done and store.is_done(j):
            t = store.result(j).get("timing") or {}
            rows.append({"job": j.id, "kind": j.kind, "wall_s": t.get("wall_s"), "cpu_s": t.get("cpu_s"),
                         "started": t.get("started"), "finished": t.get("finished"), "host": t.get("host", "")})
    return pd.DataFrame(rows, columns=["job", "kind", "wall_s", "cpu_s", "started", "finished", "host"])


def stage_time_summary(timings: pd.DataFrame) -> dict:
    """Per stage kind: jobs, summed and median job wall time (s)."""
    out = {}
    for kind, g in timings.dropna(subset=["wall_s"]).groupby("kind"):
        out[kind] = {"jobs": int(len(g)), "sum_wall_s": round(float(g.wall_s.sum()), 1),
                     "median_wall_s": round(float(g.wall_s.median()), 2)}
    return out


def write_results(run_dir: str | Path, profile, plan, outcome) -> Path:
    run = Path(run_dir)
    res = run / "results"
    tmp = run / "results.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    (tmp / "force_traces").mkdir(parents=True)
    store = JobStore(run)
    trials = gather(run, plan.jobs, outcome.done)
    trials.to_csv(tmp / "trials.csv", index=False)
    quality = []
    for j in plan.jobs:
        if j.id in outcome.done and j.kind == "quality":
            quality += outcome.done[j.id]["rows"]
        if j.id in outcome.done and j.kind == "eval" and j.tags.get("study") == "policy":
            r = outcome.done[j.id]
            for npz in (store.out_dir(j) / "traces").glob("*.npz"):
                shutil.copy(npz, tmp / "force_traces" / f"{r['task']}__{r['variant']}__{npz.stem}.npz")
        if j.id in outcome.done and j.kind == "attribute":
            r = outcome.done[j.id]
            (tmp / "attribution").mkdir(exist_ok=True)
            shutil.copy(store.out_dir(j) / r["file"], tmp / "attribution" / f"{r['task']}__{r['hand']}.json")
    if quality:
        pd.DataFrame(quality).to_csv(tmp / "inpainting_quality.csv", index=False)
    gather_clips(store, plan.jobs, outcome.done, tmp / "clips").to_csv(tmp / "clips.csv", index=False)
    timings = job_timings(store, plan.jobs, outcome.done)
    timings.to_csv(tmp / "job_timings.csv", index=False)
    (tmp / "expected.json").write_text(json.dumps(plan.expected, indent=1))
    (tmp / "failures.json").write_text(json.dumps({"failed": outcome.failed, "skipped": outcome.skipped}, indent=1))
    info = {**_run_info(profile, outcome), "stage_times": stage_time_summary(timings),
            "job_versions": job_version_sets(store, plan.jobs)}
    (tmp / "run_info.json").write_text(json.dumps(info, indent=1, default=str))
    if res.exists():
        old = run / "results.old"
        shutil.rmtree(old, ignore_errors=True)
        os.replace(res, old)
        os.replace(tmp, res)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, res)
    return res


def _run_info(profile, outcome) -> dict:
    prov = provenance()
    return {"profile": profile.name, "package_version": prov["versions"]["kinedex-bench"],
            "git_commit": prov["git_commit"], "git_dirty": prov["git_dirty"], "versions": prov["versions"],
            "jobs_done": len(outcome.done), "jobs_reused": outcome.reused, "jobs_failed": len(outcome.failed),
            "jobs_skipped": len(outcome.skipped), "wall_s": outcome.wall_s, "cpus": os.cpu_count(),
            "profile_settings": profile.to_dict()}
