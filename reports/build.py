"""Build the report of a run from its stored results (no simulation, seconds).

``build_report(run_dir)`` reads the run-directory layout described in :mod:`reports.schema`
and writes, under ``<run>/report/`` (or ``out_dir``)::

    report.md            sections with tables and links to figures/
    report.html          self-contained: figures embedded as base64 PNG, tables as HTML
    summary.json         headline numbers (machine-readable), missing cells, paper numbers
    results.csv          the trials table exactly as it was read and validated
    tables/<name>.tex    booktabs LaTeX
    tables/<name>.csv    the displayed table as CSV
    figures/<name>.png

``recompute_from_csv(results_csv)`` recomputes the headline numbers from ``results.csv`` with
the standard library alone, so tests can check the report against its own data.
"""

from __future__ import annotations

import base64
import csv
import datetime as _dt
import html
import json
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from benchmark.clips import TAXEL_FULL_SCALE_N
from benchmark.provenance import package_version
from reports import clips as C
from reports import figures as F
from reports import paper
from reports import tables as T
from reports import versions as V
from reports.schema import (
    STUDIES,
    TRIAL_COLUMNS,
    Expected,
    ForceTrace,
    RunLayout,
    SchemaError,
    describe_schema,
    format_value,
    load_expected,
    load_force_trace,
    load_run_info,
    read_inpainting_quality,
    read_trials,
)
from reports.stats import success_summary

HEADLINE_KEYS = {
    "policy": "variant",
    "collection": "collector",
    "teleop_vs_kinesthetic": "collector",
}

TABLE_NAMES = (
    "inference_success",
    "teleop_vs_kinesthetic",
    "collection_success",
    "collection_time",
    "force_tracking",
    "inpainting_quality",
    "inpainting_quality_per_task",
    "sweep",
    "failure_reasons",
)
FIGURE_NAMES = ("inference_success", "timing", "force_tracking", "sweep", "failure_reasons")

HOW_TO_READ = (
    "Every number below is recomputed from the stored trials table (results.csv, one row per "
    "collection attempt or policy-evaluation trial); nothing is re-simulated. Success cells read "
    "k/N [lo–hi%]: k successes out of N trials with the Wilson 95% score interval, so two cells "
    "whose intervals overlap widely are not reliably different. Columns marked 'paper' hold the "
    f"numbers reported in {paper.SOURCE} (successes of 20) for comparison; '—' means the paper "
    "reports no such number. A cell reading 'missing' was planned (or expected from the other "
    "cells of its table) but has no recorded trials; '(partial)' means fewer trials than planned. "
    "Times are simulated seconds over successful attempts only. summary.json holds the same "
    "numbers in machine-readable form."
)


@dataclass
class Section:
    title: str
    paragraphs: list[str] = field(default_factory=list)
    tables: list[str] = field(default_factory=list)  # table names
    figures: list[tuple[str, str]] = field(default_factory=list)  # (figure name, caption)
    bullets: list[str] = field(default_factory=list)
    raw_md: str = ""
    md: str = ""          # section-specific markdown and html (e.g. the rollout clips)
    html: str = ""


# --------------------------------------------------------------------------------------------
# headline numbers
# --------------------------------------------------------------------------------------------
def headline_numbers(trials: pd.DataFrame) -> dict:
    """Successes/trials per task×variant (policy), task×collector (collection,
    teleop_vs_kinesthetic) and param×value (sweep), computed from a validated trials table."""
    out: dict = {}
    for study, col in HEADLINE_KEYS.items():
        rows = trials[trials["study"] == study]
        d: dict = {}
        for r in success_summary(rows, ["task", col]).itertuples(index=False):
            d.setdefault(str(r.task), {})[str(getattr(r, col))] = {
                "successes": int(r.successes),
                "trials": int(r.trials),
            }
        out[study] = d
    rows = trials[trials["study"] == "sweep"].copy()
    rows["value_text"] = [format_value(v) for v in rows["value"]]
    d = {}
    for r in success_summary(rows, ["param", "value_text"]).itertuples(index=False):
        d.setdefault(str(r.param), {})[str(r.value_text)] = {
            "successes": int(r.successes),
            "trials": int(r.trials),
        }
    out["sweep"] = d
    return out


_TRUE = {"true", "1", "yes", "y", "t", "1.0"}


def recompute_from_csv(results_csv: str | Path) -> dict:
    """Headline numbers recomputed from ``results.csv`` with the ``csv`` module only.

    Same structure as ``summary.json["headline"]``: ``{study: {task: {variant|collector:
    {"successes": k, "trials": n}}}}`` for policy / collection / teleop_vs_kinesthetic, and
    ``{"sweep": {param: {value: {...}}}}``.
    """
    out: dict = {s: {} for s in (*HEADLINE_KEYS, "sweep")}
    with open(results_csv, newline="") as fh:
        for row in csv.DictReader(fh):
            study = row["study"]
            ok = row["success"].strip().lower() in _TRUE
            if study in HEADLINE_KEYS:
                cell = (
                    out[study]
                    .setdefault(row["task"], {})
                    .setdefault(row[HEADLINE_KEYS[study]], {"successes": 0, "trials": 0})
                )
            elif study == "sweep":
                cell = (
                    out["sweep"]
                    .setdefault(row["param"], {})
                    .setdefault(format_value(row["value"]), {"successes": 0, "trials": 0})
                )
            else:
                continue
            cell["trials"] += 1
            cell["successes"] += int(ok)
    return out


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------
def _jsonable(o):
    if isinstance(o, Mapping):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        return None if not math.isfinite(float(o)) else float(o)
    if isinstance(o, (np.bool_,)):
        return bool(o)
    if isinstance(o, Path):
        return str(o)
    if o is pd.NA:
        return None
    return o


def _records(df: pd.DataFrame) -> list[dict]:
    return [_jsonable(r) for r in df.to_dict(orient="records")]


def _resolve_expected(expected, layout: RunLayout) -> tuple[Expected, str]:
    if expected is None:
        if layout.expected_json.is_file():
            return load_expected(layout.expected_json), str(layout.expected_json)
        return Expected(), "none (expected cells inferred from the recorded trials)"
    if isinstance(expected, Expected):
        return expected, "passed to build_report"
    if isinstance(expected, (str, Path)):
        return load_expected(expected), str(expected)
    return Expected.from_dict(expected), "passed to build_report"


def _load_traces(directory: Path, problems: list[str]) -> list[ForceTrace]:
    if not directory.is_dir():
        return []
    out = []
    for p in sorted(directory.glob("*.npz")):
        try:
            out.append(load_force_trace(p))
        except SchemaError as exc:
            problems.append(str(exc))
    return sorted(out, key=lambda tr: (tr.task, tr.variant, tr.seed))


# --------------------------------------------------------------------------------------------
# builder
# --------------------------------------------------------------------------------------------
def build_report(
    run_dir: str | Path,
    out_dir: str | Path | None = None,
    expected: Expected | Mapping | str | Path | None = None,
) -> dict[str, Path]:
    """Regenerate the report of ``run_dir`` from its stored results.

    ``expected`` (an :class:`Expected`, an ``expected.json``-style dict or a path to one)
    overrides ``<run>/results/expected.json``. Returns ``{relative name: absolute path}`` of
    every written file. Raises FileNotFoundError without a trials table and SchemaError when it
    does not follow the schema; unreadable side files are listed under "Data problems" instead.
    """
    t0 = time.perf_counter()
    layout = RunLayout.of(Path(run_dir))
    trials_path = layout.trials_path()
    trials = read_trials(trials_path)
    problems: list[str] = []
    plan, plan_source = _resolve_expected(expected, layout)
    try:
        run_info = load_run_info(layout.run_info_json)
    except SchemaError as exc:
        problems.append(str(exc))
        run_info = {}
    traces = _load_traces(layout.force_traces_dir, problems)
    try:
        clips = C.read_clips(layout.results_dir / "clips.csv")
    except ValueError as exc:
        problems.append(str(exc))
        clips = C.read_clips(Path("/nonexistent"))
    quality = None
    if layout.inpainting_csv.is_file():
        try:
            quality = read_inpainting_quality(layout.inpainting_csv)
        except SchemaError as exc:
            problems.append(str(exc))

    out = Path(out_dir) if out_dir is not None else layout.report_dir
    (out / "tables").mkdir(parents=True, exist_ok=True)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    C.copy_clips(clips, layout.results_dir, out)
    clips_html, n_embedded = C.to_html(clips, layout.results_dir)

    def mark(rel: str) -> Path:
        p = out / rel
        written[rel] = p
        return p

    trials.to_csv(mark("results.csv"), index=False)

    tables = {
        "inference_success": T.inference_success_table(trials, plan),
        "teleop_vs_kinesthetic": T.teleop_vs_kinesthetic_table(trials, plan),
        "collection_success": T.collection_success_table(trials, plan),
        "collection_time": T.collection_time_table(trials, plan),
        "force_tracking": T.force_tracking_table(traces),
        "inpainting_quality": T.inpainting_table(quality),
        "inpainting_quality_per_task": T.inpainting_per_task_table(quality, plan),
        "sweep": T.sweep_table(trials, plan),
        "failure_reasons": T.failure_table(trials),
    }
    for name, df in tables.items():
        mark(f"tables/{name}.tex").write_text(T.to_latex(df, label="tab:" + name.replace("_", "-")))
        T.to_csv(df, mark(f"tables/{name}.csv"))

    fig_paths: dict[str, Path | None] = {
        "inference_success": F.inference_success_figure(trials, out / "figures/inference_success.png", plan),
        "timing": F.timing_figure(trials, out / "figures/timing.png", plan),
        "force_tracking": F.force_tracking_figure(traces, out / "figures/force_tracking.png"),
        "sweep": F.sweep_figure(trials, out / "figures/sweep.png"),
        "failure_reasons": F.failure_figure(trials, out / "figures/failure_reasons.png"),
    }
    for name, p in fig_paths.items():
        if p is not None:
            written[f"figures/{name}.png"] = p
        else:  # drop a stale figure of an earlier build so the report never shows old data
            (out / f"figures/{name}.png").unlink(missing_ok=True)

    missing = {name: df.attrs.get("missing", []) for name, df in tables.items() if df.attrs.get("missing")}
    counts = trials["study"].value_counts()
    study_counts = {s: int(counts.get(s, 0)) for s in STUDIES}
    generated_at = _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()
    try:
        trials_rel = str(trials_path.relative_to(layout.run_dir))
    except ValueError:
        trials_rel = str(trials_path)

    header = [h for h in (V.header_line(run_info),) if h]
    mix = V.mix_warning(run_info)
    if mix:
        header.append(f"WARNING: {mix}")
    provenance = [
        *header,
        f"run directory: {layout.run_dir.resolve()}",
        f"trials table: {trials_rel} ({len(trials)} trials: "
        + ", ".join(f"{s} {n}" for s, n in study_counts.items())
        + ")",
        f"force traces: {len(traces)}; inpainting rows: {0 if quality is None else len(quality)}",
        f"plan (expected cells): {plan_source}",
    ]
    for key in ("git_commit", "git_describe", "git_dirty", "package_version", "profile"):
        if key in run_info:
            provenance.append(f"{key}: {run_info[key]}")
    for key, val in run_info.items():
        if key not in ("git_commit", "git_describe", "git_dirty", "package_version", "profile") and (
            isinstance(val, (str, int, float, bool))
        ):
            provenance.append(f"{key}: {val}")
    if not run_info:
        provenance.append("run info: none recorded (results/run_info.json absent)")
    provenance += [
        f"report generated {generated_at} by reports.build (kinedex-bench {package_version()})",
        f"paper numbers: {paper.SOURCE_LONG}",
    ]

    sections = [
        Section("How to read this report", [HOW_TO_READ]),
        Section("Provenance", bullets=provenance),
        Section(
            "Policy inference",
            [
                "Policies evaluated per task and variant (study 'policy'): the full tactile Diffusion "
                "Policy with force-informed control, and the ablations without force control, "
                "without tactile input and without occlusion inpainting."
            ],
            ["inference_success"],
            [
                (
                    "inference_success",
                    "Success rate per task and variant, ours vs paper (Wilson 95% error bars).",
                )
            ],
        ),
        Section(
            "Policies trained on kinesthetic vs teleoperated demonstrations",
            ["Same policy, trained on demonstrations of each collector (study 'teleop_vs_kinesthetic')."],
            ["teleop_vs_kinesthetic"],
        ),
        Section(
            "Demonstration collection",
            [
                "Collection attempts per task and collector (study 'collection'); a success is a "
                "demonstration that completed the task."
            ],
            ["collection_success", "collection_time"],
            [
                (
                    "timing",
                    "Time per successful demonstration per task and collector; the paper's "
                    "kinesthetic/teleop time ratio annotated.",
                )
            ],
        ),
        Section(
            "Force tracking",
            [
                "Predicted (policy output) vs sensed fingertip force, with force-informed control (full) "
                "and without it (no_force_control)."
            ],
            ["force_tracking"],
            [("force_tracking", "Thumb force over time, predicted vs sensed.")],
        ),
        Section(
            "Rollouts",
            ["One success and one failure per collection and policy cell (the lowest seed of each): the "
             "front view with the five fingertip pads' normal taxel forces beside it (thumb at the top; "
             f"black 0 N to yellow at {TAXEL_FULL_SCALE_N} N per taxel), the outcome as caption."],
            md=C.to_markdown(clips), html=clips_html,
        ),
        Section(
            "Occlusion inpainting",
            ["Image quality of the hand-occlusion inpainting against the unoccluded render."],
            ["inpainting_quality", "inpainting_quality_per_task"],
        ),
        Section(
            "Parameter sweeps",
            ["Success and time as one operator or environment parameter varies (study 'sweep')."],
            ["sweep"],
            [("sweep", "Success rate (Wilson 95% bars) and median time vs parameter value.")],
        ),
        Section(
            "Failure reasons",
            [],
            ["failure_reasons"],
            [("failure_reasons", "Failed trials per study and condition, stacked by reason.")],
        ),
        Section(
            "Missing cells",
            [] if missing else ["Nothing planned is missing."],
            bullets=[m for ms in missing.values() for m in ms],
        ),
    ]
    if problems:
        sections.append(
            Section(
                "Data problems", ["These side files could not be read and were skipped."], bullets=problems
            )
        )
    sections.append(Section("Trials table schema", raw_md=describe_schema()))

    elapsed = time.perf_counter() - t0
    md = _render_markdown(sections, tables, fig_paths, header)
    mark("report.md").write_text(md)
    mark("report.html").write_text(_render_html(sections, tables, fig_paths, header))

    summary = {
        "generated_at": generated_at,
        "generated_by": f"reports.build (kinedex-bench {package_version()})",
        "run_dir": str(layout.run_dir.resolve()),
        "trials_file": trials_rel,
        "n_trials": len(trials),
        "studies": study_counts,
        "headline": headline_numbers(trials),
        "rates": {
            "policy": _records(success_summary(trials[trials["study"] == "policy"], ["task", "variant"])),
            "collection": _records(
                success_summary(trials[trials["study"] == "collection"], ["task", "collector"])
            ),
            "teleop_vs_kinesthetic": _records(
                success_summary(trials[trials["study"] == "teleop_vs_kinesthetic"], ["task", "collector"])
            ),
            "sweep": _records(T.sweep_summary(trials)),
        },
        "missing": missing,
        "problems": problems,
        "version_warning": mix,
        "clips": {"recorded": int(len(clips)), "embedded": int(n_embedded)},
        "run_info": _jsonable(run_info),
        "paper": paper.as_dict(),
        "build_seconds": round(elapsed, 3),
        "files": sorted([*written, "summary.json"]),
    }
    mark("summary.json").write_text(json.dumps(_jsonable(summary), indent=2, allow_nan=False) + "\n")
    return written


# --------------------------------------------------------------------------------------------
# rendering
# --------------------------------------------------------------------------------------------
def _render_markdown(
    sections: list[Section], tables: dict[str, pd.DataFrame], figs: dict[str, Path | None], header=()
) -> str:
    lines = ["# KineDex benchmark report", ""]
    if header:
        lines += [*(f"**{h}**  " for h in header), ""]
    for s in sections:
        lines += [f"## {s.title}", ""]
        for p in s.paragraphs:
            lines += [p, ""]
        for b in s.bullets:
            lines.append(f"- {b}")
        if s.bullets:
            lines.append("")
        for name in s.tables:
            df = tables[name]
            lines += [f"### {df.attrs.get('title', name)}", "", T.to_markdown(df), ""]
            for n in df.attrs.get("notes", []):
                lines.append(f"*{n}*  ")
            lines += [f"LaTeX: `tables/{name}.tex` · CSV: `tables/{name}.csv`", ""]
        for name, caption in s.figures:
            if figs.get(name) is not None:
                lines += [f"![{caption}](figures/{name}.png)", "", f"*Figure: {caption}*", ""]
            else:
                lines += [f"*Figure '{name}': nothing to draw (no trials recorded).*", ""]
        if s.md:
            lines += [s.md, ""]
        if s.raw_md:
            lines += [s.raw_md, ""]
    return "\n".join(lines)


_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;max-width:1200px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{border-bottom:2px solid #ddd;padding-bottom:.3em}h2{border-bottom:1px solid #eee;margin-top:2em}
table{border-collapse:collapse;margin:.6em 0;font-size:.88em}
th,td{border:1px solid #ccc;padding:.25em .55em;text-align:left;white-space:nowrap}
th{background:#f3f3f3}tr:nth-child(even) td{background:#fafafa}
td.missing{background:#fde8e8;color:#a00;font-weight:600}
.note{font-size:.85em;color:#555;margin:.1em 0}.files{font-size:.85em;color:#555}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.88em;color:#444}.scroll{overflow-x:auto}
code{background:#f5f5f5;padding:0 .2em}
.header{color:#444;margin:.2em 0}.warning{background:#fff3cd;border:1px solid #e0c060;padding:.4em .6em}
""" + C.CSS


def _schema_html() -> str:
    b = "\n".join(
        f"<tr><td><code>{html.escape(c.name)}</code></td><td>{html.escape(c.dtype)}</td>"
        f"<td>{html.escape(c.meaning)}</td></tr>"
        for c in TRIAL_COLUMNS
    )
    head = "<thead><tr><th>column</th><th>dtype</th><th>meaning</th></tr></thead>"
    return f"<table>{head}<tbody>\n{b}\n</tbody></table>"


def _render_html(
    sections: list[Section], tables: dict[str, pd.DataFrame], figs: dict[str, Path | None], header=()
) -> str:
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>KineDex benchmark report</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>KineDex benchmark report</h1>",
        *(f'<p class="{"warning" if h.startswith("WARNING") else "header"}">{html.escape(h)}</p>' for h in header),
    ]
    for s in sections:
        out.append(f"<h2>{html.escape(s.title)}</h2>")
        out += [f"<p>{html.escape(p)}</p>" for p in s.paragraphs]
        if s.bullets:
            out.append("<ul>" + "".join(f"<li>{html.escape(b)}</li>" for b in s.bullets) + "</ul>")
        for name in s.tables:
            df = tables[name]
            out.append(f"<h3>{html.escape(df.attrs.get('title', name))}</h3>")
            out.append(f'<div class="scroll">{T.to_html(df)}</div>')
            out += [f'<p class="note">{html.escape(n)}</p>' for n in df.attrs.get("notes", [])]
            out.append(
                f'<p class="files">tables/{html.escape(name)}.tex · tables/{html.escape(name)}.csv</p>'
            )
        for name, caption in s.figures:
            p = figs.get(name)
            if p is None:
                out.append(
                    f'<p class="note">Figure {html.escape(name)}: nothing to draw (no trials recorded).</p>'
                )
                continue
            data = base64.b64encode(Path(p).read_bytes()).decode("ascii")
            out.append(
                f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
                f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            )
        if s.html:
            out.append(s.html)
        if s.raw_md:
            out.append(_schema_html())
    out.append("</body></html>")
    return "\n".join(out) + "\n"
