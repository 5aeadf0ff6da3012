"""Report tables: pure functions of the stored results returning display DataFrames.

Every table function takes the trials table (or a side table) and, optionally, what the run
planned (an :class:`~reports.schema.Expected`, a :class:`~reports.schema.StudyPlan` or a plain
``expected.json``-style dict). Cells are preformatted strings, so the renderers
(:mod:`reports.render`: Markdown, LaTeX, CSV, HTML) only lay them out.

Conventions:

* a study without any rows gives a one-row table whose ``status`` says ``"no trials recorded"``;
* a planned (or otherwise expected) cell without trials reads ``"missing"``, never dropped;
  ``df.attrs["missing"]`` lists those cells as text;
* success cells read ``"k/N [lo–hi%]"`` (Wilson 95%), with ``"(partial)"`` appended when fewer
  trials than ``trials_per_cell`` were recorded;
* ``df.attrs["title"]`` and ``df.attrs["notes"]`` carry a caption and footnotes.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from reports import paper
from reports.schema import COLLECTORS, STUDIES, VARIANTS, Expected, ForceTrace, StudyPlan, format_value
from reports.stats import format_success, success_summary

NO_TRIALS = "no trials recorded"
MISSING = "missing"
NOT_IN_PAPER = "—"
ALL_TASKS_ROW = "all tasks"

PlanLike = Expected | StudyPlan | Mapping | None


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------
def resolve_plan(expected: PlanLike, study: str) -> StudyPlan:
    """The :class:`StudyPlan` for ``study`` from any accepted form of ``expected``."""
    if expected is None:
        return StudyPlan()
    if isinstance(expected, StudyPlan):
        return expected
    if isinstance(expected, Expected):
        return expected.for_study(study)
    return Expected.from_dict(expected).for_study(study)


def variant_key(v: str) -> tuple[int, str]:
    return (VARIANTS.index(v), "") if v in VARIANTS else (len(VARIANTS), v)


def collector_key(c: str) -> tuple[int, str]:
    pc = paper.paper_collector(c)
    return (COLLECTORS.index(pc), c) if pc in COLLECTORS else (len(COLLECTORS), c)


def _ordered(observed: Iterable[str], planned: Sequence[str], key: Callable | None = None) -> list[str]:
    """Planned names in plan order, then recorded-but-unplanned ones (sorted by ``key``)."""
    planned = list(dict.fromkeys(planned))
    extra = sorted(set(observed) - set(planned), key=key)
    if not planned:
        return extra
    return planned + extra


def _finish(
    df: pd.DataFrame, title: str, notes: Sequence[str] = (), missing: Sequence[str] = (), empty: bool = False
) -> pd.DataFrame:
    df = df.reset_index(drop=True)
    df.attrs["title"] = title
    df.attrs["notes"] = list(notes)
    df.attrs["missing"] = list(missing)
    df.attrs["empty"] = empty
    return df


def status_table(title: str, message: str = NO_TRIALS, notes: Sequence[str] = ()) -> pd.DataFrame:
    """A one-row table standing in for one that has no data."""
    return _finish(pd.DataFrame({"status": [message]}), title, notes, empty=True)


def _cell(k: int, n: int, planned: int | None) -> str:
    s = format_success(k, n)
    if planned and n < planned:
        s += " (partial)"
    return s


def _fmt(x: float, spec: str = ".1f", none: str = "—") -> str:
    return none if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _study(trials: pd.DataFrame, study: str) -> pd.DataFrame:
    return trials[trials["study"] == study]


def _group_keys(rows: pd.DataFrame, candidates: Sequence[str], planned: Mapping[str, Sequence[str]]):
    """Extra row keys among ``candidates`` that vary (in the data or the plan), with their values."""
    keys, values = [], []
    for c in candidates:
        vals = _ordered(rows[c].unique(), planned.get(c, ()), key=collector_key if c == "collector" else None)
        if len(vals) > 1:
            keys.append(c)
            values.append(vals)
    return keys, values


def _counts(rows: pd.DataFrame, by: list[str]) -> dict[tuple, tuple[int, int]]:
    s = success_summary(rows, by)
    return {
        tuple(getattr(r, c) for c in by): (int(r.trials), int(r.successes)) for r in s.itertuples(index=False)
    }


# --------------------------------------------------------------------------------------------
# success tables: tasks x (variants | collectors), ours beside the paper's where it has a number
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SuccessTable:
    """One success table as data: which study, which column (``variant`` or ``collector``), which
    other keys split it into row groups when they vary, and the paper's number of a cell (None:
    the table has no paper columns)."""

    study: str
    title: str
    column: str
    groups: tuple[str, ...]
    planned_groups: Callable[[StudyPlan], dict]
    planned_columns: Callable[[StudyPlan], Sequence[str]]
    column_key: Callable[[str], tuple]
    notes: Callable[[pd.DataFrame], list[str]]
    paper: Callable[[str, str], int | None] | None = None
    paper_trials: int = 0
    paper_applies: Callable[[dict], bool] = lambda group: True    # e.g. only kinesthetic-trained policies


def success_table(spec: SuccessTable, trials: pd.DataFrame, expected: PlanLike = None) -> pd.DataFrame:
    """Successes/trials per task x column (Wilson 95% interval), a pooled 'all tasks' row per group,
    and the paper's k/N beside each cell when ``spec.paper`` is given; planned cells without trials
    read ``missing``."""
    plan = resolve_plan(expected, spec.study)
    rows = _study(trials, spec.study)
    if rows.empty:
        return status_table(spec.title)
    keys, key_values = _group_keys(rows, spec.groups, spec.planned_groups(plan))
    tasks = _ordered(rows["task"].unique(), plan.tasks, key=paper.task_order_key)
    cols = _ordered(rows[spec.column].unique(), spec.planned_columns(plan), key=spec.column_key)
    counts = _counts(rows, [*keys, "task", spec.column])
    with_paper = spec.paper is not None

    def ours(c):
        return f"{c}: ours" if with_paper else c

    out, missing = [], []
    for combo in itertools.product(*key_values) if keys else [()]:
        group = dict(zip(keys, combo))
        applies = with_paper and spec.paper_applies(group)
        pooled = {c: [0, 0, 0, 0] for c in cols}      # ours k, ours n, paper k, tasks with a paper number
        for task in tasks:
            rec = {**group, "task": task}
            for c in cols:
                pk = spec.paper(task, c) if applies else None
                if (*combo, task, c) in counts:
                    n, k = counts[(*combo, task, c)]
                    rec[ours(c)] = _cell(k, n, plan.trials_per_cell)
                    pooled[c][:2] = [pooled[c][0] + k, pooled[c][1] + n]
                    if pk is not None:
                        pooled[c][2] += pk
                        pooled[c][3] += 1
                else:
                    rec[ours(c)] = MISSING
                    missing.append(f"{spec.study}: " + ", ".join(
                        f"{a}={b}" for a, b in [*group.items(), ("task", task), (spec.column, c)]))
                if with_paper:
                    rec[f"{c}: paper"] = f"{pk}/{spec.paper_trials}" if pk is not None else NOT_IN_PAPER
            out.append(rec)
        rec = {**group, "task": ALL_TASKS_ROW}
        for c in cols:
            k, n, pk, pt = pooled[c]
            rec[ours(c)] = format_success(k, n) if n else MISSING
            if with_paper:
                rec[f"{c}: paper"] = f"{pk}/{spec.paper_trials * pt}" if pt else NOT_IN_PAPER
        out.append(rec)
    return _finish(pd.DataFrame(out), spec.title, spec.notes(rows), missing)


def _hands(rows: pd.DataFrame) -> str:
    return ", ".join(sorted(rows["hand"].unique()))


POLICY_SUCCESS = SuccessTable(
    study="policy", title="Policy inference success (successes/trials, Wilson 95% interval)", column="variant",
    groups=("collector", "hand"), planned_groups=lambda plan: {"collector": plan.collectors},
    planned_columns=lambda plan: plan.variants, column_key=variant_key,
    paper=paper.paper_policy, paper_trials=paper.POLICY_TRIALS,
    paper_applies=lambda g: "collector" not in g or paper.paper_collector(g["collector"]) == "kinesthetic",
    notes=lambda rows: [
        f"paper: {paper.SOURCE}, XHand, {paper.POLICY_TRIALS} trials per cell, policies trained on "
        "kinesthetic demonstrations; '—' = not reported",
        f"'{ALL_TASKS_ROW}' pools the recorded tasks; its paper cell pools the paper's numbers over the same tasks",
        f"hand(s): {_hands(rows)}; collector(s): {', '.join(sorted(rows['collector'].unique()))}",
    ])
POLICY_STATE_SUCCESS = SuccessTable(
    study="policy_state", title="State-mode policy success: the harness's self-check (successes/trials, Wilson 95% "
    "interval)", column="variant", groups=("collector", "hand"),
    planned_groups=lambda plan: {"collector": plan.collectors},
    planned_columns=lambda plan: plan.variants, column_key=variant_key,
    notes=lambda rows: [
        "policies conditioned on the true scene (object_state: object poses and task values) instead of the "
        "cameras, with tactile input and proprioception; a recipe that cannot learn from it will not learn "
        "from pixels. The paper has no such table",
        f"hand(s): {_hands(rows)}; collector(s): {', '.join(sorted(rows['collector'].unique()))}",
    ])
COLLECTION_SUCCESS = SuccessTable(
    study="collection", title="Demonstration collection success (successful demos/attempts, Wilson 95% interval)",
    column="collector", groups=("hand",), planned_groups=lambda plan: {},
    planned_columns=lambda plan: plan.collectors, column_key=collector_key,
    paper=paper.paper_collection, paper_trials=paper.COLLECTION_TRIALS,
    notes=lambda rows: [f"paper: {paper.SOURCE}, Inspire hand, {paper.COLLECTION_TRIALS} attempts per cell; "
                        "'—' = not reported", f"hand(s): {_hands(rows)}"])
TELEOP_VS_KINESTHETIC = SuccessTable(
    study="teleop_vs_kinesthetic", title="Policy success by training-data collector (successes/trials, Wilson 95% "
    "interval)", column="collector", groups=("variant", "hand"), planned_groups=lambda plan: {"variant": plan.variants},
    planned_columns=lambda plan: plan.collectors, column_key=collector_key,
    notes=lambda rows: ["columns: the collector whose demonstrations trained the evaluated policy",
                        f"variant(s): {', '.join(sorted(set(rows['variant']) - {''}) or ['(none)'])}; "
                        f"hand(s): {_hands(rows)}"])


def inference_success_table(trials: pd.DataFrame, expected: PlanLike = None) -> pd.DataFrame:
    """Policy success per task x variant (study ``"policy"``), ours beside the paper's k/20."""
    return success_table(POLICY_SUCCESS, trials, expected)


def state_success_table(trials: pd.DataFrame, expected: PlanLike = None) -> pd.DataFrame:
    """State-mode policy success per task x variant (study ``"policy_state"``)."""
    return success_table(POLICY_STATE_SUCCESS, trials, expected)


def collection_success_table(trials: pd.DataFrame, expected: PlanLike = None) -> pd.DataFrame:
    """Successful demos / attempts per task x collector, ours beside the paper's k/20."""
    return success_table(COLLECTION_SUCCESS, trials, expected)


def teleop_vs_kinesthetic_table(trials: pd.DataFrame, expected: PlanLike = None) -> pd.DataFrame:
    """Policy success per task x training-data collector (study ``"teleop_vs_kinesthetic"``)."""
    return success_table(TELEOP_VS_KINESTHETIC, trials, expected)


def _kin_teleop(collectors: Sequence[str]) -> tuple[str | None, str | None]:
    kin = next((c for c in collectors if paper.paper_collector(c) == "kinesthetic"), None)
    tel = next((c for c in collectors if paper.paper_collector(c) == "teleop"), None)
    return kin, tel


def collection_time_table(trials: pd.DataFrame, expected: PlanLike = None) -> pd.DataFrame:
    """Median / mean time per successful demo per task × collector, and the kinesthetic/teleop
    time ratio beside the paper's."""
    title = "Time per successful demonstration (s) and kinesthetic/teleop time ratio"
    plan = resolve_plan(expected, "collection")
    rows = _study(trials, "collection")
    if rows.empty:
        return status_table(title)
    tasks = _ordered(rows["task"].unique(), plan.tasks, key=paper.task_order_key)
    collectors = _ordered(rows["collector"].unique(), plan.collectors, key=collector_key)
    summ = success_summary(rows, ["task", "collector"])
    look = {(r.task, r.collector): r for r in summ.itertuples(index=False)}
    kin, tel = _kin_teleop(collectors)
    out, missing = [], []
    for task in [*tasks, ALL_TASKS_ROW]:
        rec = {"task": task}
        stats = {}
        for c in collectors:
            if task == ALL_TASKS_ROW:
                sub = rows[(rows["collector"] == c) & rows["success"]]["duration_s"].dropna()
                med, mean, nok = (sub.median(), sub.mean(), len(sub)) if len(sub) else (math.nan, math.nan, 0)
                present = bool(len(rows[rows["collector"] == c]))
            else:
                r = look.get((task, c))
                present = r is not None
                med, mean, nok = (
                    (r.median_duration_s, r.mean_duration_s, r.successes) if r else (None, None, 0)
                )
            stats[c] = (med, mean)
            if not present:
                rec[f"{c}: median s"] = rec[f"{c}: mean s"] = MISSING
                rec[f"{c}: demos"] = MISSING
                if task != ALL_TASKS_ROW:
                    missing.append(f"collection time: task={task}, collector={c}")
            else:
                rec[f"{c}: median s"] = _fmt(med)
                rec[f"{c}: mean s"] = _fmt(mean)
                rec[f"{c}: demos"] = str(int(nok))
                cell = rows[rows["collector"] == c] if task == ALL_TASKS_ROW else \
                    rows[(rows["collector"] == c) & (rows["task"] == task)]
                rec[f"{c}: CPU s/demo"] = _cpu_per_demo(cell)
        if kin and tel:
            (kmed, kmean), (tmed, tmean) = stats[kin], stats[tel]
            rec["ratio of means (ours)"] = _ratio(kmean, tmean)
            rec["ratio of medians (ours)"] = _ratio(kmed, tmed)
        pr = paper.paper_time_ratio(task)
        rec["ratio (paper)"] = pr.label() if pr else NOT_IN_PAPER
        out.append(rec)
    notes = [
        "times are over successful demonstrations only ('demos' = how many); '—' = no successful demo",
        "CPU s/demo: the CPU seconds of every attempt of the cell (failed ones too: what collecting costs) over "
        "its successful demos; '—' where an attempt recorded no cost or none succeeded",
        f"ratio = {kin or 'kinesthetic'} time / {tel or 'teleop'} time; paper ({paper.SOURCE}) gives no "
        "absolute times: "
        + "; ".join(f"{t}: {r.note} ({r.label()})" for t, r in paper.COLLECTION_TIME_RATIO.items()),
    ]
    return _finish(pd.DataFrame(out), title, notes, missing)


def _cpu_per_demo(cell: pd.DataFrame) -> str:
    """CPU seconds of all attempts of a cell over its successes (``cpu_s`` column), or '—'."""
    if "cpu_s" not in cell or cell.empty or cell["cpu_s"].isna().any() or not cell["success"].any():
        return _fmt(None)
    return _fmt(float(cell["cpu_s"].sum()) / int(cell["success"].sum()))


def _ratio(a, b) -> str:
    if (
        a is None
        or b is None
        or (isinstance(a, float) and math.isnan(a))
        or (isinstance(b, float) and math.isnan(b))
        or b == 0
    ):
        return NOT_IN_PAPER
    return f"{a / b:.2f}"


# --------------------------------------------------------------------------------------------
# policies trained on teleop vs kinesthetic demonstrations
# --------------------------------------------------------------------------------------------
# --------------------------------------------------------------------------------------------
# failure reasons
# --------------------------------------------------------------------------------------------
def condition_label(study: str, collector: str, variant: str, param: str = "", value="") -> str:
    """What distinguishes a trial's group within its study, as one short label."""
    if study == "collection":
        return collector
    if study == "policy":
        return variant if collector in ("", "kinesthetic") else f"{variant} ({collector})"
    if study == "teleop_vs_kinesthetic":
        return collector if variant in ("", "full") else f"{collector}/{variant}"
    if study == "attribution":
        return f"{collector}/{format_value(value)}"
    base = "/".join(x for x in (collector, variant) if x)
    return f"{param}={format_value(value)}" + (f" ({base})" if base else "")


def with_condition(trials: pd.DataFrame) -> pd.DataFrame:
    df = trials.copy()
    df["condition"] = [
        condition_label(s, c, v, p, x)
        for s, c, v, p, x in zip(df["study"], df["collector"], df["variant"], df["param"], df["value"])
    ]
    return df


def failure_table(trials: pd.DataFrame) -> pd.DataFrame:
    """Failure counts per study / task / condition (collector or variant) / reason."""
    title = "Failure reasons (count of failed trials per group)"
    if trials.empty:
        return status_table(title)
    df = with_condition(trials)
    df["failure_reason"] = df["failure_reason"].where(df["failure_reason"] != "", "unspecified")
    keys = ["study", "task", "condition"]
    size = df.groupby(keys).size().rename("trials")
    fails = df[~df["success"]]
    if fails.empty:
        return status_table(title, "no failures recorded")
    counts = fails.groupby([*keys, "failure_reason"]).size().rename("count").reset_index()
    counts = counts.join(size, on=keys)
    counts["share of trials"] = [f"{100 * c / n:.0f}%" for c, n in zip(counts["count"], counts["trials"])]
    counts["_s"] = counts["study"].map(STUDIES.index)
    counts["_t"] = counts["task"].map(lambda t: paper.ALL_TASKS.index(t) if t in paper.ALL_TASKS else 99)
    first = df.drop_duplicates("condition").set_index("condition")
    cond_order = sorted(
        first.index,
        key=lambda c: (first.at[c, "param"], _value_sort_key(format_value(first.at[c, "value"])), c),
    )
    counts["_c"] = counts["condition"].map({c: i for i, c in enumerate(cond_order)})
    counts = counts.sort_values(
        ["_s", "_t", "task", "_c", "count", "failure_reason"], ascending=[True, True, True, True, False, True]
    )
    counts = counts.drop(columns=["_s", "_t", "_c"])
    counts["count"] = counts["count"].astype(str)
    counts["trials"] = counts["trials"].astype(str)
    notes = [
        "condition: collector for collection, variant for policy, training collector for "
        "teleop_vs_kinesthetic, param=value for sweeps; 'unspecified' = failure without a reason"
    ]
    return _finish(counts, title, notes)


def failure_counts(trials: pd.DataFrame) -> pd.DataFrame:
    """Failed trials per (study, condition) × reason — the data of the stacked-bar figure."""
    df = with_condition(trials[~trials["success"]])
    if df.empty:
        return pd.DataFrame()
    df["failure_reason"] = df["failure_reason"].where(df["failure_reason"] != "", "unspecified")
    df["group"] = df["study"] + ": " + df["condition"]
    counts = df.groupby(["group", "failure_reason"]).size().unstack(fill_value=0)
    first = df.drop_duplicates("group").set_index("group")
    order = sorted(
        counts.index,
        key=lambda g: (
            STUDIES.index(first.at[g, "study"]),
            first.at[g, "param"],
            _value_sort_key(format_value(first.at[g, "value"])),
            g,
        ),
    )
    return counts.loc[order]


# --------------------------------------------------------------------------------------------
# inpainting quality
# --------------------------------------------------------------------------------------------
_METRICS = (
    ("psnr_masked", "PSNR masked (dB)", ".2f"),
    ("ssim_masked", "SSIM masked", ".3f"),
    ("psnr_full", "PSNR full (dB)", ".2f"),
    ("ssim_full", "SSIM full", ".3f"),
    ("mask_iou", "mask IoU", ".3f"),
)


def inpainting_table(quality: pd.DataFrame | None) -> pd.DataFrame:
    """Image quality per segmenter × inpainter × view, mean over tasks."""
    title = "Occlusion inpainting quality per inpainter and view (mean over tasks)"
    if quality is None or quality.empty:
        return status_table(title, "no inpainting results recorded")
    g = quality.groupby(["segmenter", "inpainter", "view"], sort=True)
    agg = g.agg(
        **{m: (m, "mean") for m, _, _ in _METRICS}, tasks=("task", "nunique"), frames=("frames", "sum")
    )
    agg = agg.reset_index()
    out = agg[["segmenter", "inpainter", "view"]].copy()
    for m, label, spec in _METRICS:
        out[label] = [_fmt(x, spec) for x in agg[m]]
    out["tasks"] = agg["tasks"].astype(str)
    out["frames"] = agg["frames"].astype(str)
    return _finish(
        out, title, ["PSNR/SSIM against the unoccluded render; 'masked' = inside the occlusion mask"]
    )


def inpainting_per_task_table(quality: pd.DataFrame | None, expected: PlanLike = None) -> pd.DataFrame:
    """Image quality per task × segmenter × inpainter × view; planned tasks without rows read missing."""
    title = "Occlusion inpainting quality per task"
    if quality is None or quality.empty:
        return status_table(title, "no inpainting results recorded")
    plan = resolve_plan(expected, "inpainting")
    tasks = _ordered(quality["task"].unique(), plan.tasks, key=paper.task_order_key)
    recs, missing = [], []
    for task in tasks:
        sub = quality[quality["task"] == task].sort_values(["segmenter", "inpainter", "view"])
        if sub.empty:
            recs.append(
                {
                    "task": task,
                    "segmenter": MISSING,
                    "inpainter": MISSING,
                    "view": MISSING,
                    **{label: MISSING for _, label, _ in _METRICS},
                    "frames": MISSING,
                }
            )
            missing.append(f"inpainting: task={task}")
            continue
        for r in sub.itertuples(index=False):
            recs.append(
                {
                    "task": task,
                    "segmenter": r.segmenter,
                    "inpainter": r.inpainter,
                    "view": r.view,
                    **{label: _fmt(getattr(r, m), spec) for m, label, spec in _METRICS},
                    "frames": str(r.frames),
                }
            )
    return _finish(pd.DataFrame(recs), title, missing=missing)


# --------------------------------------------------------------------------------------------
# sweeps
# --------------------------------------------------------------------------------------------
def _value_sort_key(v: str):
    try:
        return (0, float(v), "")
    except ValueError:
        return (1, 0.0, v)


def sweep_summary(trials: pd.DataFrame) -> pd.DataFrame:
    """Numeric sweep summary: param, condition, value (text), trials, successes, rate, CI, times."""
    rows = _study(trials, "sweep")
    if rows.empty:
        return pd.DataFrame()
    df = rows.copy()
    df["value_text"] = [format_value(v) for v in df["value"]]
    df["condition"] = [
        "/".join(x for x in (c, v) if x) or "—" for c, v in zip(df["collector"], df["variant"])
    ]
    s = success_summary(df, ["param", "condition", "value_text"])
    s["_k"] = s["value_text"].map(_value_sort_key)
    return s.sort_values(["param", "condition", "_k"]).drop(columns="_k").reset_index(drop=True)


def sweep_table(trials: pd.DataFrame, expected: PlanLike = None) -> pd.DataFrame:
    """Success rate and median time of successful trials per swept parameter value (all tasks)."""
    title = "Parameter sweeps: success and time per parameter value (pooled over tasks)"
    plan = resolve_plan(expected, "sweep")
    s = sweep_summary(trials)
    if s.empty:
        return status_table(title)
    recs, missing = [], []
    params = _ordered(s["param"].unique(), list(plan.params))
    for p in params:
        sp = s[s["param"] == p]
        conditions = list(sp["condition"].unique()) or ["—"]
        for cond in conditions:
            sc = sp[sp["condition"] == cond]
            look = {r.value_text: r for r in sc.itertuples(index=False)}
            values = list(dict.fromkeys([*plan.params.get(p, ()), *look]))
            values.sort(key=_value_sort_key)
            for v in values:
                r = look.get(v)
                if r is None:
                    recs.append(
                        {
                            "param": p,
                            "condition": cond,
                            "value": v,
                            "success": MISSING,
                            "rate": MISSING,
                            "median time s": MISSING,
                            "mean time s": MISSING,
                        }
                    )
                    missing.append(f"sweep: param={p}, condition={cond}, value={v}")
                    continue
                recs.append(
                    {
                        "param": p,
                        "condition": cond,
                        "value": v,
                        "success": _cell(r.successes, r.trials, plan.trials_per_cell),
                        "rate": f"{100 * r.rate:.0f}%",
                        "median time s": _fmt(r.median_duration_s),
                        "mean time s": _fmt(r.mean_duration_s),
                    }
                )
    notes = [
        "times over successful trials only; condition = collector/variant of the swept trials",
        f"tasks: {', '.join(sorted(_study(trials, 'sweep')['task'].unique(), key=paper.task_order_key))}",
    ]
    return _finish(pd.DataFrame(recs), title, notes, missing)


# --------------------------------------------------------------------------------------------
# force tracking (from the force traces)
# --------------------------------------------------------------------------------------------
def force_tracking_table(traces: Sequence[ForceTrace], contact_threshold: float = 0.5) -> pd.DataFrame:
    """Per task × variant: RMS error between predicted and sensed fingertip force over every step,
    and over the contact steps (predicted > ``contact_threshold`` N) the thumb's Pearson r (mean of
    the per-trial r) and mean absolute error (:mod:`reports.force_tracking`)."""
    from .force_tracking import aggregate_tracking, force_tracking_stats

    title = "Force tracking: does the sensed force follow the predicted force?"
    if not traces:
        return status_table(title, "no force traces recorded")
    groups: dict[tuple[str, str], list[ForceTrace]] = {}
    for tr in traces:
        groups.setdefault((tr.task, tr.variant), []).append(tr)
    recs = []
    for task, variant in sorted(groups, key=lambda k: (paper.task_order_key(k[0]), variant_key(k[1]))):
        trs = groups[(task, variant)]
        err = np.concatenate([tr.predicted - tr.sensed for tr in trs])
        sensed = np.concatenate([tr.sensed for tr in trs])
        recs.append(
            {
                "task": task,
                "variant": variant,
                "traces": str(len(trs)),
                "thumb RMSE N": _fmt(
                    float(np.sqrt(np.mean(err[:, 0] ** 2))) if len(err) else math.nan, ".2f"
                ),
                "all fingers RMSE N": _fmt(float(np.sqrt(np.mean(err**2))) if len(err) else math.nan, ".2f"),
                "mean sensed thumb N": _fmt(
                    float(np.mean(np.abs(sensed[:, 0]))) if len(err) else math.nan, ".2f"
                ),
                **_contact_tracking(trs, contact_threshold, force_tracking_stats, aggregate_tracking),
            }
        )
    notes = ["RMSE pooled over every time step of every trace (seed)",
             f"contact columns: steps where the predicted thumb force exceeds {contact_threshold:g} N; r is the mean "
             "of the per-trial Pearson correlations (trials with a defined r / all), MAE weighted by samples"]
    return _finish(pd.DataFrame(recs), title, notes)


def _contact_tracking(trs, threshold, stats_fn, aggregate_fn) -> dict:
    agg = aggregate_fn([stats_fn(tr.predicted, tr.sensed, threshold) for tr in trs])["thumb"]
    return {"thumb r (contact)": f"{_fmt(agg['r_mean'], '.2f')} ({agg['trials_with_r']}/{agg['trials']})",
            "thumb MAE N (contact)": _fmt(agg["mae"], ".2f"), "contact steps": str(agg["samples"])}
