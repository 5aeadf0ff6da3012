"""Rollouts you can watch: a success and a failure clip per collection and policy cell, embedded in
``report.html`` (front view with the tactile heat map beside it, the outcome as caption).

Reads ``results/clips.csv`` and ``results/clips/*.mp4`` (written by the pipeline). The html stays
self-contained and small: clips are embedded as base64 ``<video>`` until ``budget_bytes`` is used
(default 15 MB; a quick run's ~100 clips take a few MB), then listed as files in ``report/clips/``.
"""

from __future__ import annotations

import base64
import html
import shutil
from pathlib import Path

import pandas as pd

COLUMNS = ["study", "task", "hand", "collector", "variant", "seed", "success", "failure_reason", "file"]
BUDGET_BYTES = 15_000_000


def read_clips(path: Path) -> pd.DataFrame:
    """The clips table (empty when the run recorded none); SchemaError-free: bad rows are dropped."""
    if not path.is_file():
        return pd.DataFrame(columns=COLUMNS)
    df = pd.read_csv(path, keep_default_na=False)
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{path}: missing columns {missing}")
    df["success"] = df["success"].astype(str).str.lower().isin(["true", "1"])
    return df[COLUMNS]


def caption(row) -> str:
    cond = row["variant"] or row["collector"]
    outcome = "success" if row["success"] else f"failure: {row['failure_reason'] or 'unknown'}"
    return f"{row['task']} · {cond} · seed {row['seed']} · {outcome}"


def copy_clips(clips: pd.DataFrame, results_dir: Path, report_dir: Path) -> list[Path]:
    out = []
    for f in clips["file"]:
        src = results_dir / f
        if src.is_file():
            dst = report_dir / f
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(src, dst)
            out.append(dst)
    return out


def _cells(clips: pd.DataFrame):
    keys = ["study", "task", "hand", "collector", "variant"]
    return clips.sort_values([*keys, "success"], ascending=[True] * 5 + [False]).groupby(keys, sort=False)


def to_html(clips: pd.DataFrame, results_dir: Path, budget_bytes: int = BUDGET_BYTES) -> tuple[str, int]:
    """The gallery's html and how many clips were embedded (the rest are linked)."""
    if clips.empty:
        return '<p class="note">No rollout clips were recorded in this run.</p>', 0
    used, n, parts = 0, 0, []
    for (study, task, hand, collector, variant), g in _cells(clips):
        label = f"{study} · {task} · {hand} · {variant or collector}"
        parts.append(f'<div class="cell"><h4>{html.escape(label)}</h4>')
        for _, row in g.iterrows():
            path = results_dir / row["file"]
            cap = html.escape(caption(row))
            size = path.stat().st_size if path.is_file() else 0
            if size and used + size <= budget_bytes:
                data = base64.b64encode(path.read_bytes()).decode("ascii")
                parts.append(f'<figure class="clip"><video controls loop muted playsinline preload="metadata" '
                             f'src="data:video/mp4;base64,{data}"></video><figcaption>{cap}</figcaption></figure>')
                used += size
                n += 1
            else:
                parts.append(f'<p class="note">{cap}: {html.escape(row["file"])} (not embedded: size budget)</p>')
        parts.append("</div>")
    return '<div class="clips">' + "".join(parts) + "</div>", n


def to_markdown(clips: pd.DataFrame) -> str:
    if clips.empty:
        return "*No rollout clips were recorded in this run.*"
    return "\n".join(f"- [{caption(r)}]({r['file']})" for _, r in clips.iterrows())


CSS = (".clips{display:flex;flex-wrap:wrap;gap:.8em}.cell{border:1px solid #eee;padding:.3em .5em}"
       ".cell h4{margin:.2em 0;font-size:.9em}.clip{display:inline-block;margin:.2em}"
       ".clip video{width:220px;image-rendering:pixelated}.clip figcaption{font-size:.8em;max-width:220px}")
