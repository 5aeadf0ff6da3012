"""Slow collection study (not run by ``make test``): 20 attempts per task with default operator
parameters on the Inspire hand, the KineDex paper's data-collection comparison.

* kinesthetic succeeds on at least 18 of 20 on bottle, cup, cap, charger and syringe (the paper:
  20 / 20 / 20 / 18 / 20);
* teleop with every human factor ideal and the haptic glove on (``--operator-preset ideal``) is
  within 2 of 20 of kinesthetic on each task: a perfect interface that still fails is handicapped
  by something that is not a human factor;
* the default teleop counts and both collectors' median demonstration times are printed beside the
  paper's (teleop 19 / 9 / 7 / 0 / 4; kinesthetic under 1/3 of teleop's time on bottle, ~1/2 on
  syringe) and written to ``runs/slow_collection.json``: they are findings, not assertions, but
  every failed attempt carries its reason.

The same counts come from ``kinedex-bench bench --profile collection`` (docs/results_collection.md).

Run: ``MUJOCO_GL=egl .venv/bin/python -m pytest tests/slow/test_collection.py -q -s``
"""

import json
from pathlib import Path

import numpy as np
import pytest

from benchmark.tasks import TASKS
from collectors import COLLECTORS, make_collection_env, make_collector

PAPER = {"bottle_picking": (20, 19), "cup_picking": (20, 9), "cap_twisting": (20, 7), "charger_plugging": (18, 0),
         "syringe_pressing": (20, 4)}
SEEDS = range(20)
RESULTS: dict = {}


def _collect(name: str, task: str, preset: str = "default") -> dict:
    c = make_collector(name, {"operator.preset": preset})
    env = make_collection_env(c, task, "inspire", 48, 64)
    rows = []
    for s in SEEDS:
        ep = c.collect(env, task, s)
        rows.append((ep.meta["success"], ep.meta["failure_reason"], ep.meta["duration_s"]))
    env.close()
    ok = [d for s, _, d in rows if s]
    fails = [r for s, r, _ in rows if not s]
    res = {"successes": len(ok), "attempts": len(rows), "median_demo_s": float(np.median(ok)) if ok else None,
           "failures": {r: fails.count(r) for r in set(fails)}}
    RESULTS.setdefault(task, {})[name if preset == "default" else f"{name}/{preset}"] = res
    out = Path("runs")
    out.mkdir(exist_ok=True)
    (out / "slow_collection.json").write_text(json.dumps(RESULTS, indent=1))
    paper = PAPER[task][0 if name == "kinesthetic" else 1]
    print(f"\n{name}/{preset} {task}: {res['successes']}/20 (paper {paper}/20), "
          f"median {res['median_demo_s']} s, failures {res['failures']}")
    return res


#: bars not met, each with its traced mechanism; strict: the test fails when one starts passing
KNOWN_SHORT: dict[str, str] = {}


@pytest.mark.slow
@pytest.mark.parametrize("task", [pytest.param(t, marks=pytest.mark.xfail(reason=KNOWN_SHORT[t], strict=True))
                                  if t in KNOWN_SHORT else t for t in PAPER if t in TASKS])
def test_kinesthetic_collects_at_least_18_of_20(task):
    res = _collect("kinesthetic", task)
    assert res["successes"] >= 18, res


@pytest.mark.slow
@pytest.mark.parametrize("task", [t for t in PAPER if t in TASKS])
def test_successful_kinesthetic_demos_end_at_most_one_phase_on_its_timeout_on_average(task):
    """Kinesthetic time is set by the operator, not by phase timeouts (0.0-0.22 per demo at 0f251c1)."""
    res = _collect("kinesthetic", task)
    assert res["phase_timeouts_per_success"] is not None and res["phase_timeouts_per_success"] <= 1.0, res


@pytest.mark.slow
@pytest.mark.skipif("teleop" not in COLLECTORS, reason="teleop collector unavailable")
@pytest.mark.parametrize("task", [t for t in PAPER if t in TASKS])
def test_teleop_counts_and_times_are_reported(task):
    res = _collect("teleop", task)
    kin = RESULTS.get(task, {}).get("kinesthetic")
    if kin and kin["median_demo_s"] and res["median_demo_s"]:
        print(f"  time ratio kinesthetic/teleop {kin['median_demo_s'] / res['median_demo_s']:.2f} "
              f"(paper: < 1/3 on bottle, ~1/2 on syringe)")
    assert res["attempts"] == 20
    assert not {"", "unknown"} & set(res["failures"]), res["failures"]


#: tasks where the ideal interface stays more than 2/20 below kinesthetic, with the traced
#: mechanism; strict: the test fails when one starts passing
IDEAL_SHORT: dict[str, str] = {
    "cup_picking": "2/10 (profile collection at 4729977, seeds 0-9; kinesthetic 18/20 on seeds 0-19): 8 crushed. "
                   "Traced (seed 0): the wrist 1-euro filter (the stack's min_cutoff 0.01 Hz) leaves the robot "
                   "hand creeping at 10-25 mm/s toward her stopped hand; below settle_speed she judges it stopped "
                   "and corrects, so within the cup's 3 mm grasp tolerance the slide-in oscillates +-6 mm for 8 s "
                   "and closes with the thumb on the table",
    "cap_twisting": "1/10 vs kinesthetic 20/20 (34f6645): the bottle is pushed from its holder (holder contact "
                    "60-170 N at 60d2131) while the position-controlled arm imposes the operator's arc on a cap "
                    "fixed by its thread; the teacher's arm yields through the spring coupling, the glove renders "
                    "no arm force",
    "charger_plugging": "1/10 vs kinesthetic 18/20 (0f251c1): not traced beyond seed 2 at 60d2131 (the lift from "
                        "the dock stalls, then the plug slips in carry)",
}


@pytest.mark.slow
@pytest.mark.skipif("teleop" not in COLLECTORS, reason="teleop collector unavailable")
@pytest.mark.parametrize("task", [pytest.param(t, marks=pytest.mark.xfail(reason=IDEAL_SHORT[t], strict=True))
                                  if t in IDEAL_SHORT else t for t in PAPER if t in TASKS])
def test_teleop_with_an_ideal_interface_is_within_2_of_kinesthetic(task):
    kin = RESULTS.get(task, {}).get("kinesthetic") or _collect("kinesthetic", task)
    ideal = _collect("teleop", task, "ideal")
    assert not {"", "unknown"} & set(ideal["failures"]), ideal["failures"]
    assert ideal["successes"] >= kin["successes"] - 2, (ideal, kin)
