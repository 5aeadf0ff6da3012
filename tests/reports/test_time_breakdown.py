"""The 'Where the time goes' figure and table: built from the trials table's time_<activity>_s
columns, the figure's bars are the table's means, and each collector's stacked sum is the mean
time per successful demo that the kinesthetic/teleop time ratio is computed from."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from reports.figures_time import draw_time_breakdown
from reports.schema import read_trials
from reports.synthetic import EXPECTED, make_trials
from reports.tables import collection_time_table
from reports.time_breakdown import time_breakdown_table


def test_the_report_shows_the_figure_beside_the_timing_figure(built):
    run, written = built
    rep = run / "report"
    assert (rep / "figures/time_breakdown.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert written["tables/collection_time_by_activity.csv"].is_file()
    md = (rep / "report.md").read_text()
    assert md.index("figures/timing.png") < md.index("figures/time_breakdown.png")
    assert "Where the time goes" in md and "time_<activity>_s" in md
    assert "time_breakdown.png" not in (rep / "report.html").read_text()      # embedded, not linked


def test_the_figure_numbers_are_the_trials_table_means(built):
    run, _ = built
    raw = pd.read_csv(run / "report/results.csv")
    ok = raw[(raw["study"] == "collection") & raw["success"]]
    cols = [c for c in raw.columns if c.startswith("time_") and c.endswith("_s")]
    assert cols and np.allclose(ok[cols].sum(axis=1), ok["duration_s"])       # a demo's activities sum to it
    means = ok.groupby(["task", "collector"])[cols].mean()
    fig = draw_time_breakdown(read_trials(run / "report/results.csv"), EXPECTED)
    ax = fig.axes[0]
    bars = [(t, c) for t in EXPECTED["studies"]["collection"]["tasks"]
            for c in EXPECTED["studies"]["collection"]["collectors"]]
    assert [t.get_text() for t in ax.get_xticklabels()] == [c for _, c in bars]
    containers = ax.containers
    assert [b.get_label() for b in containers] == [c[len("time_"):-len("_s")] for c in cols]
    for bc, col in zip(containers, cols):
        heights = [p.get_height() for p in bc.patches]
        assert heights == pytest.approx([means.loc[cell, col] for cell in bars], abs=1e-9)


def test_the_stacked_sums_are_the_means_the_time_ratio_uses(built):
    run, _ = built
    trials = read_trials(run / "report/results.csv")
    time = collection_time_table(trials, EXPECTED).set_index("task")
    parts = time_breakdown_table(trials, EXPECTED)
    assert len(parts) == 6
    for _, row in parts.iterrows():
        assert row["sum s"] == time.loc[row["task"], f"{row['collector']}: mean s"]
        assert row["kin/teleop ratio of sums"] == time.loc[row["task"], "ratio of means (ours)"]

def test_without_activity_columns_there_is_nothing_to_draw():
    trials = make_trials()
    trials = trials[[c for c in trials.columns if not c.startswith("time_")]]
    assert draw_time_breakdown(trials) is None
    assert time_breakdown_table(trials).attrs["empty"]


def test_summary_json_holds_the_breakdown(built):
    import json

    run, _ = built
    summary = json.loads((run / "report/summary.json").read_text())
    rows = summary["time_by_activity"]
    assert {(r["task"], r["collector"]) for r in rows} == {
        (t, c) for t in EXPECTED["studies"]["collection"]["tasks"] for c in ("kinesthetic", "teleop")}
    assert {r["activity"] for r in rows} >= {"moving", "waiting", "timeout", "other"}


def test_cpu_per_demo_is_every_attempts_cost_over_the_successes():
    from reports.schema import validate_trials

    trials = make_trials()
    coll = trials["study"] == "collection"
    trials.loc[coll, "cpu_s"] = 2.0
    trials = validate_trials(trials)
    time = collection_time_table(trials, EXPECTED).set_index("task")
    cells = trials[coll].groupby(["task", "collector"])["success"].agg(["sum", "size"])
    (task, collector), (ok, n) = next((k, v) for k, v in cells.iterrows() if 0 < v["sum"] < v["size"])
    assert time.loc[task, f"{collector}: CPU s/demo"] == f"{2.0 * n / ok:.1f}"    # failed attempts cost too
    one = trials.index[coll & (trials["task"] == task) & (trials["collector"] == collector)][0]
    trials.loc[one, "cpu_s"] = float("nan")            # an attempt without a recorded cost
    time = collection_time_table(trials, EXPECTED).set_index("task")
    assert time.loc[task, f"{collector}: CPU s/demo"] == "—"
