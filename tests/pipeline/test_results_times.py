"""The collect stage keeps each attempt's operator time by activity, and the trials table holds it
as tidy columns time_<activity>_s that sum to duration_s (NaN without a simulated operator)."""

import math

from benchmark.app.pipeline.jobs import Job
from benchmark.app.pipeline.results import TIME_COLUMNS, gather
from benchmark.app.pipeline.stages import _attempt_row
from collectors.operator.timing import ACTIVITIES


def _meta(seed, times=None):
    info = {} if times is None else {"time_by_activity": times}
    return {"seed": seed, "success": True, "failure_reason": None, "duration_s": 2.5, "collector_info": info}


def test_attempt_rows_keep_the_time_by_activity_and_gather_makes_tidy_columns(tmp_path):
    times = dict.fromkeys(ACTIVITIES, 0.0) | {"moving": 1.0, "waiting": 1.2, "grasping": 0.3}
    rows = [_attempt_row(_meta(0, times)), _attempt_row(_meta(1))]
    assert rows[0]["time_by_activity"] == times and "time_by_activity" not in rows[1]
    job = Job("c", "collect", {"task": "bottle_picking", "hand": "inspire", "collector": "kinesthetic",
                               "seeds": [0, 1]}, tags={"study": "collection"})
    ev = Job("e", "eval", {}, tags={"study": "policy"})
    done = {"c": {"attempts": rows},
            "e": {"task": "bottle_picking", "hand": "xhand", "collector": "kinesthetic", "variant": "full",
                  "trials": [{"seed": 0, "success": True, "failure_reason": "", "duration_s": 8.0}]}}
    t = gather(tmp_path, [job, ev], done)
    assert TIME_COLUMNS == tuple(f"time_{a}_s" for a in ACTIVITIES)
    assert list(t.columns[-len(TIME_COLUMNS) - 1:]) == [*TIME_COLUMNS, "cpu_s"]
    assert t["cpu_s"].isna().all(), "these attempts recorded no compute cost"
    first = t.iloc[0]
    assert first["time_moving_s"] == 1.0 and first["time_waiting_s"] == 1.2
    assert math.isclose(sum(first[c] for c in TIME_COLUMNS), first["duration_s"])
    assert all(math.isnan(t.iloc[i][c]) for i in (1, 2) for c in TIME_COLUMNS)
    # what the report reads back: float columns, NaN where nothing was recorded
    from reports.schema import read_trials
    from reports.time_breakdown import breakdown

    t.to_csv(tmp_path / "trials.csv", index=False)
    back = read_trials(tmp_path / "trials.csv")
    assert all(back[c].dtype == "float64" for c in TIME_COLUMNS)
    b = breakdown(back).set_index("activity")
    assert b.loc["waiting", "mean_s"] == 1.2 and b.loc["waiting", "demos"] == 1    # seed 1 recorded none
