"""Report figures (PNG). Pure functions of the stored results.

Figures are drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas directly, so
nothing here touches pyplot's global state or switches the process-wide backend. Each function
returns the written path, or ``None`` when there is nothing to draw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from reports import paper
from reports.force_tracking import pearson
from reports.schema import ForceTrace
from reports.stats import wilson_interval
from reports.tables import (
    PlanLike,
    _ordered,
    collector_key,
    failure_counts,
    resolve_plan,
    sweep_summary,
    variant_key,
)

DPI = 110
STYLE = {
    "font.size": 11,
    "axes.titlesize": 12,
    "axes.labelsize": 11,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "legend.fontsize": 10,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.alpha": 0.3,
}
PALETTE = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
)


def _new(w: float, h: float, nrows: int = 1, ncols: int = 1, **kw):
    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def _save(fig: Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, format="png")
    return path


def _tick_label(task: str) -> str:
    return task.replace("_", "\n", 1) if len(task) > 12 else task


# --------------------------------------------------------------------------------------------
def timing_figure(trials: pd.DataFrame, path: str | Path, expected: PlanLike = None) -> Path | None:
    """Per-demo durations of successful collection attempts per task and collector."""
    rows = trials[(trials["study"] == "collection") & trials["success"] & trials["duration_s"].notna()]
    if rows.empty:
        return None
    plan = resolve_plan(expected, "collection")
    all_rows = trials[trials["study"] == "collection"]
    tasks = _ordered(all_rows["task"].unique(), plan.tasks, key=paper.task_order_key)
    collectors = _ordered(all_rows["collector"].unique(), plan.collectors, key=collector_key)
    width = 0.8 / max(1, len(collectors))
    rng = np.random.default_rng(0)
    with mpl.rc_context(STYLE):
        fig, axes = _new(max(6.0, 1.5 * len(tasks) + 2), 4.8)
        ax = axes[0, 0]
        ymax = float(rows["duration_s"].max())
        for j, c in enumerate(collectors):
            color = PALETTE[j % len(PALETTE)]
            for i, task in enumerate(tasks):
                d = rows[(rows["task"] == task) & (rows["collector"] == c)]["duration_s"].to_numpy()
                x = i + (j - (len(collectors) - 1) / 2) * width
                if len(d) == 0:
                    ax.text(x, 0, "none", ha="center", va="bottom", fontsize=8, rotation=90, color=color)
                    continue
                ax.boxplot(
                    [d],
                    positions=[x],
                    widths=width * 0.8,
                    showfliers=False,
                    patch_artist=True,
                    boxprops={"facecolor": color, "alpha": 0.25, "edgecolor": color},
                    medianprops={"color": color, "linewidth": 2},
                    whiskerprops={"color": color},
                    capprops={"color": color},
                    manage_ticks=False,
                )
                ax.scatter(
                    x + rng.uniform(-width * 0.25, width * 0.25, len(d)),
                    d,
                    s=12,
                    color=color,
                    alpha=0.8,
                    zorder=3,
                    label=c,
                )
        kin = next((c for c in collectors if paper.paper_collector(c) == "kinesthetic"), None)
        tel = next((c for c in collectors if paper.paper_collector(c) == "teleop"), None)
        for i, task in enumerate(tasks):
            parts = []
            pr = paper.paper_time_ratio(task)
            if pr:
                parts.append(f"paper {pr.relation} {pr.value:.2f}")
            if kin and tel:
                k = rows[(rows["task"] == task) & (rows["collector"] == kin)]["duration_s"]
                t = rows[(rows["task"] == task) & (rows["collector"] == tel)]["duration_s"]
                if len(k) and len(t) and t.mean() > 0:
                    parts.append(f"ours {k.mean() / t.mean():.2f}")
            if parts:
                ax.text(
                    i, ymax * 1.04, "kin/teleop\n" + "\n".join(parts), ha="center", va="bottom", fontsize=8.5
                )
        ax.set_ylim(0, ymax * 1.3)
        ax.set_xticks(range(len(tasks)), [_tick_label(t) for t in tasks])
        ax.set_xlabel("task")
        ax.set_ylabel("time per successful demo (s)")
        ax.set_title("Demonstration time per task and collector (successful demos)")
        handles, labels = ax.get_legend_handles_labels()
        uniq = dict(zip(labels, handles))
        ax.legend(uniq.values(), uniq.keys(), title="collector", loc="upper left", bbox_to_anchor=(1.0, 1.0))
        return _save(fig, path)


# --------------------------------------------------------------------------------------------
def inference_success_figure(
    trials: pd.DataFrame, path: str | Path, expected: PlanLike = None
) -> Path | None:
    """Success rate per task for each policy variant, ours vs the paper's, Wilson 95% error bars."""
    rows = trials[trials["study"] == "policy"]
    if rows.empty:
        return None
    plan = resolve_plan(expected, "policy")
    note = ""
    collectors = sorted(rows["collector"].unique(), key=collector_key)
    if len(collectors) > 1:  # the paper's ablation is of kinesthetic-trained policies: show one collector
        chosen = next((c for c in collectors if paper.paper_collector(c) == "kinesthetic"), collectors[0])
        rows = rows[rows["collector"] == chosen]
        note = f"; policies trained on {chosen} demos"
    tasks = _ordered(rows["task"].unique(), plan.tasks, key=paper.task_order_key)
    variants = _ordered(rows["variant"].unique(), plan.variants, key=variant_key)
    ncols = 2 if len(variants) > 1 else 1
    nrows = math.ceil(len(variants) / ncols)
    with mpl.rc_context(STYLE):
        fig, axes = _new(
            max(6.5, 0.75 * len(tasks) * ncols + 2), 3.4 * nrows + 0.6, nrows, ncols, sharey=True
        )
        x = np.arange(len(tasks))
        w = 0.38
        for idx, v in enumerate(variants):
            ax = axes[idx // ncols, idx % ncols]
            for offset, who in ((-w / 2, "ours"), (w / 2, "paper")):
                rates, lo, hi = [], [], []
                for task in tasks:
                    if who == "ours":
                        d = rows[(rows["task"] == task) & (rows["variant"] == v)]["success"]
                        k, n = int(d.sum()), len(d)
                    else:
                        pk = paper.paper_policy(task, v)
                        k, n = (pk, paper.POLICY_TRIALS) if pk is not None else (0, 0)
                    if n == 0:
                        rates.append(np.nan)
                        lo.append(0)
                        hi.append(0)
                        if who == "ours":
                            ax.text(
                                x[len(rates) - 1] + offset,
                                2,
                                "missing",
                                rotation=90,
                                ha="center",
                                va="bottom",
                                fontsize=8,
                                color="#b00",
                            )
                        continue
                    r = k / n
                    a, b = wilson_interval(k, n)
                    rates.append(100 * r)
                    lo.append(100 * (r - a))
                    hi.append(100 * (b - r))
                ax.bar(
                    x + offset,
                    rates,
                    w,
                    yerr=[lo, hi],
                    capsize=2.5,
                    color=PALETTE[0] if who == "ours" else "#bbbbbb",
                    edgecolor="#333333" if who == "paper" else PALETTE[0],
                    hatch="//" if who == "paper" else None,
                    label=who if idx == 0 else None,
                    error_kw={"elinewidth": 1},
                )
            ax.set_title(paper.VARIANT_LABELS.get(v, v))
            ax.set_xticks(x, [_tick_label(t) for t in tasks], rotation=45, ha="right", fontsize=8.5)
            ax.set_ylim(0, 105)
            if idx % ncols == 0:
                ax.set_ylabel("success rate (%)")
        for idx in range(len(variants), nrows * ncols):
            axes[idx // ncols, idx % ncols].set_visible(False)
        fig.legend(
            loc="outside upper center",
            ncols=2,
            title=f"ours vs paper ({paper.SOURCE}); bars: Wilson 95% interval{note}",
        )
        return _save(fig, path)


# --------------------------------------------------------------------------------------------
FORCE_TASKS = ("charger_plugging", "egg_picking")
FORCE_VARIANTS = ("full", "no_force_control")


def force_tracking_figure(
    traces: Sequence[ForceTrace],
    path: str | Path,
    tasks: Sequence[str] = FORCE_TASKS,
    variants: Sequence[str] = FORCE_VARIANTS,
    finger: int = 0,
    contact_threshold: float = 0.5,
) -> Path | None:
    """Predicted vs sensed thumb force over time, with (``full``) and without force control; each
    panel gives Pearson r over the steps where the prediction asks for contact (> 0.5 N) and, beside
    ours, what the paper's Figure 4 shows for that variant.

    Uses the lowest-seed trace of each task × variant; falls back to whichever tasks/variants
    have traces when the preferred ones have none.
    """
    if not traces:
        return None
    have = {(tr.task, tr.variant) for tr in traces}
    use_tasks = [t for t in tasks if any(tt == t for tt, _ in have)]
    if not use_tasks:
        use_tasks = sorted({t for t, _ in have}, key=paper.task_order_key)[:2]
    use_vars = [v for v in variants if any(vv == v for _, vv in have)]
    if not use_vars:
        use_vars = sorted({v for _, v in have}, key=variant_key)[:2]
    finger_name = ("thumb", "index", "middle", "ring", "pinky")[finger]
    with mpl.rc_context(STYLE):
        fig, axes = _new(5.0 * len(use_vars) + 0.5, 3.0 * len(use_tasks) + 0.5, len(use_tasks), len(use_vars))
        for i, task in enumerate(use_tasks):
            for j, v in enumerate(use_vars):
                ax = axes[i, j]
                cand = [tr for tr in traces if tr.task == task and tr.variant == v]
                label = paper.VARIANT_LABELS.get(v, v)
                if not cand:
                    ax.text(
                        0.5,
                        0.5,
                        "no trace recorded",
                        ha="center",
                        va="center",
                        transform=ax.transAxes,
                        color="#b00",
                    )
                    ax.set_title(f"{task} — {label}")
                    continue
                tr = min(cand, key=lambda c: c.seed)
                ax.plot(tr.t, tr.sensed[:, finger], color=PALETTE[0], lw=1.6, label="sensed")
                ax.plot(tr.t, tr.predicted[:, finger], color=PALETTE[1], lw=1.4, ls="--", label="predicted")
                contact = tr.predicted[:, finger] > contact_threshold
                r = pearson(tr.predicted[contact, finger], tr.sensed[contact, finger])
                ax.set_title(f"{task} — {label} (seed {tr.seed}; r = {r:.2f} over {int(contact.sum())} "
                             "contact steps)" if np.isfinite(r) else f"{task} — {label} (seed {tr.seed}; r undefined)")
                if v in paper.FORCE_TRACKING_FINDING:
                    ax.text(0.01, 0.97, paper.FORCE_TRACKING_FINDING[v], transform=ax.transAxes, va="top",
                            fontsize=8, color="#555")
                ax.set_xlabel("time (s)")
                ax.set_ylabel(f"{finger_name} force (N)")
                if i == 0 and j == 0:
                    ax.legend(loc="best")
        return _save(fig, path)


# --------------------------------------------------------------------------------------------
def sweep_figure(trials: pd.DataFrame, path: str | Path) -> Path | None:
    """Success rate (Wilson 95% bars) and median time vs swept value, one row per parameter."""
    s = sweep_summary(trials)
    if s.empty:
        return None
    params = list(s["param"].unique())
    with mpl.rc_context(STYLE):
        fig, axes = _new(11.0, 3.4 * len(params) + 0.3, len(params), 2)
        for i, p in enumerate(params):
            sp = s[s["param"] == p]
            values = list(dict.fromkeys(sp["value_text"]))
            try:
                xs = {v: float(v) for v in values}
                numeric = True
            except ValueError:
                xs = {v: k for k, v in enumerate(values)}
                numeric = False
            ax_s, ax_t = axes[i, 0], axes[i, 1]
            for j, cond in enumerate(sp["condition"].unique()):
                sc = sp[sp["condition"] == cond]
                color = PALETTE[j % len(PALETTE)]
                x = [xs[v] for v in sc["value_text"]]
                r = 100 * sc["rate"].to_numpy(float)
                yerr = [r - 100 * sc["ci_low"].to_numpy(float), 100 * sc["ci_high"].to_numpy(float) - r]
                ax_s.errorbar(x, r, yerr=yerr, marker="o", capsize=3, color=color, label=cond)
                ax_t.plot(x, sc["median_duration_s"].to_numpy(float), marker="s", color=color, label=cond)
            for ax in (ax_s, ax_t):
                ax.set_xlabel(p)
                if not numeric:
                    ax.set_xticks(list(xs.values()), list(xs.keys()))
            ax_s.set_ylim(-3, 105)
            ax_s.set_ylabel("success rate (%)")
            ax_t.set_ylabel("median time, successful (s)")
            ax_s.set_title(f"{p}: success")
            ax_t.set_title(f"{p}: time")
            ax_s.legend(loc="best", title="condition")
        return _save(fig, path)


# --------------------------------------------------------------------------------------------
def failure_figure(trials: pd.DataFrame, path: str | Path) -> Path | None:
    """Failed trials per study/condition, stacked by failure reason."""
    counts = failure_counts(trials)
    if counts.empty:
        return None
    counts = counts.loc[:, counts.sum().sort_values(ascending=False).index]
    with mpl.rc_context(STYLE):
        fig, axes = _new(9.0, 0.42 * len(counts) + 1.8)
        ax = axes[0, 0]
        y = np.arange(len(counts))
        left = np.zeros(len(counts))
        for j, reason in enumerate(counts.columns):
            vals = counts[reason].to_numpy(float)
            ax.barh(y, vals, left=left, color=PALETTE[j % len(PALETTE)], label=reason)
            left += vals
        ax.set_yticks(y, list(counts.index))
        ax.invert_yaxis()
        ax.set_xlabel("failed trials (count)")
        ax.set_title("Failure reasons by study and condition")
        ax.legend(title="failure reason", loc="upper left", bbox_to_anchor=(1.0, 1.0))
        return _save(fig, path)
