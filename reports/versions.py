"""The software a run's numbers came from, as the report's header states it, and the warning when
its jobs were made with different versions (read from ``run_info.json``; see
:mod:`benchmark.app.pipeline.versions`)."""

from __future__ import annotations

from benchmark.provenance import TRACKED, describe_versions

_NAMES = (*TRACKED, "python")


def header_line(run_info: dict) -> str | None:
    """``profile quick · commit 4558951 · mujoco 4.0.1, pin 3.8.0, ...`` (None without run info)."""
    if not run_info:
        return None
    parts = []
    if run_info.get("profile"):
        parts.append(f"profile {run_info['profile']}")
    commit = run_info.get("git_commit")
    if commit:
        parts.append(f"commit {commit[:10]}" + (" (uncommitted changes)" if run_info.get("git_dirty") else ""))
    else:
        parts.append("commit unknown (not run from a git checkout)")
    at = job_commits(run_info)
    if at and (len(at) > 1 or next(iter(at)) != commit):
        # some jobs were reused from a checkout other than the one that gathered the results
        parts.append("jobs at commit " + ", ".join(c[:10] + (f" ({n})" if n else "") for c, n in at.items()))
    v = run_info.get("versions")
    parts.append(describe_versions(v, _NAMES) if v else "package versions not recorded")
    return " · ".join(parts)


def job_commits(run_info: dict) -> dict[str, int]:
    """``{commit: finished jobs made at it}`` over the run's version groups, most jobs first (0 where
    a run recorded the commits but not their counts)."""
    at: dict[str, int] = {}
    for g in run_info.get("job_versions") or []:
        for c in g.get("git_commits") or []:
            at[c] = at.get(c, 0) + (g.get("commit_jobs") or {}).get(c, 0)
    return dict(sorted(at.items(), key=lambda kv: -kv[1]))


def mix_warning(run_info: dict) -> str | None:
    """A sentence when the run's jobs ran with more than one set of package versions, or with other
    versions than the process that gathered the results; None when they all agree."""
    sets = run_info.get("job_versions") or []
    now = {n: (run_info.get("versions") or {}).get(n) for n in _NAMES}
    if len(sets) > 1:
        groups = "; ".join(f"{g['jobs']} job(s) with "
                           + (describe_versions(g["versions"], _NAMES) if g.get("versions") else "no recorded versions")
                           for g in sets)
        return f"this run mixes package versions across its jobs ({groups}): its cells may not be comparable"
    if len(sets) == 1 and run_info.get("versions") and sets[0].get("versions") != now:
        got = describe_versions(sets[0]["versions"], _NAMES) if sets[0].get("versions") else "no recorded versions"
        return (f"the jobs ran with {got}, but the results were gathered with {describe_versions(now, _NAMES)}")
    return None
