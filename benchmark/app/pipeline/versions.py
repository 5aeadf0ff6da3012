"""Which software versions a run's jobs were made with, and the guard that keeps a run from mixing them.

Every finished job stores the :func:`benchmark.provenance.provenance` of the process that ran it
(``result.json``). A run resumed with other versions of the packages that decide its numbers
(:data:`benchmark.provenance.TRACKED`) would silently mix old and new outcomes in one table, so
:func:`check_resume` refuses it unless the user allows the change; the mix is then recorded in
``run_info.json`` (:func:`job_version_sets`) and the report warns about it.
"""

from __future__ import annotations

from collections.abc import Iterable

from benchmark.provenance import TRACKED, describe_versions, version_changes, versions

from .jobs import Job, JobStore


class VersionChangeError(ValueError):
    """A run directory holds jobs made with other package versions than the installed ones."""


def _tracked(v: dict | None) -> dict:
    return {n: (v or {}).get(n) for n in (*TRACKED, "python")}


def job_version_sets(store: JobStore, jobs: Iterable[Job]) -> list[dict]:
    """Finished jobs grouped by the tracked versions they ran with, largest group first:
    ``[{"versions": {...} | None, "jobs": n, "kinds": {kind: n}, "git_commits": [...],
    "commit_jobs": {commit: n}}]``; ``versions`` is None for jobs that recorded none (made before
    provenance was recorded)."""
    groups: dict[str, dict] = {}
    for j in jobs:
        if not store.is_done(j):
            continue
        prov = store.provenance(j)
        v = _tracked(prov["versions"]) if prov else None
        key = repr(sorted(v.items())) if v else "unrecorded"
        g = groups.setdefault(key, {"versions": v, "jobs": 0, "kinds": {}, "git_commits": [], "commit_jobs": {}})
        g["jobs"] += 1
        g["kinds"][j.kind] = g["kinds"].get(j.kind, 0) + 1
        commit = (prov or {}).get("git_commit")
        if commit:
            if commit not in g["git_commits"]:
                g["git_commits"].append(commit)
            g["commit_jobs"][commit] = g["commit_jobs"].get(commit, 0) + 1
    return sorted(groups.values(), key=lambda g: -g["jobs"])


def check_resume(store: JobStore, jobs: Iterable[Job], allow_change: bool = False, log=print) -> list[dict]:
    """Compare the versions of the run's finished jobs with the installed ones. Raises
    :class:`VersionChangeError` when they differ, unless ``allow_change`` (then it logs a warning).
    Returns :func:`job_version_sets` of the finished jobs."""
    sets = job_version_sets(store, jobs)
    now = versions()
    problems = []
    for g in sets:
        if g["versions"] is None:
            problems.append(f"{g['jobs']} finished job(s) recorded no versions (made before kinedex-bench "
                            "recorded them)")
            continue
        diff = version_changes(g["versions"], now, (*TRACKED, "python"))
        if diff:
            problems.append(f"{g['jobs']} finished job(s) ran with "
                            + ", ".join(f"{n} {a or 'absent'}" for n, (a, _) in diff.items())
                            + "; installed now: " + ", ".join(f"{n} {b or 'absent'}" for n, (_, b) in diff.items()))
    if problems:
        msg = (f"run directory {store.root.parent} was made with other package versions than the installed ones "
               f"({describe_versions(now, (*TRACKED, 'python'))}):\n  " + "\n  ".join(problems)
               + "\nResuming would mix outcomes of different simulators or libraries in one table. Reinstall the "
                 "locked versions (`make install`), use a new --out directory, or pass --allow-version-change "
                 "to resume anyway (the report then warns that the run mixes versions).")
        if not allow_change:
            raise VersionChangeError(msg)
        log("WARNING: " + msg.replace("\nResuming would", "\nResuming anyway (--allow-version-change); it would"))
    return sets
