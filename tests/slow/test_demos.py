"""Slow check (not run by ``make test``; ~20 CPU-minutes): the policy study's demonstrations
(issue 16). Kinesthetic teaching with the XHand succeeds on at least 18 of 20 attempts (seeds
0-19, 48x64) on each of the nine tasks, and 100 successful demonstrations of a task cost at most
15 CPU-minutes (9 CPU-s per success, every attempt's cost, failed ones too).

The same counts and costs come from ``kinedex-bench bench --profile demos``
(``docs/results_demos.md``, the collection table's "CPU s/demo"). Tasks whose measured run misses
a bar are strict xfails that carry the measurement and its traced mechanism, so the marker must
go the day the task meets it.

Run: ``MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python -m pytest tests/slow/test_demos.py -q -s``
"""

from functools import cache

import pytest

from benchmark.app.cli.collect import collect_seeds, summarise
from benchmark.app.pipeline.profiles import NINE_TASKS, get_profile
from collectors import make_collector

pytestmark = pytest.mark.slow

PROFILE = get_profile("demos")
SEEDS = range(PROFILE.collect_seed0, PROFILE.collect_seed0 + PROFILE.collection_attempts)
CPU_S_PER_SUCCESS = 15 * 60 / 100

#: task -> the measured count below 18/20 and its traced mechanism (docs/results_demos.md)
SHORT: dict[str, str] = {
    "cap_twisting": "15/20 (3 bottle_dropped, 2 gave_up). A bottle jammed tilted in its holder is pulled out "
                    "(seeds 5, 11, 14), or the open fingers catch the cap and the neck turning back (back-phase "
                    "contact stops) until the give-up time (seeds 13, 17). Each 100 deg wrist turn turns the cap "
                    "34-46 deg: the pads creep round it (MuJoCo's soft friction; with noslip_iterations 10: "
                    "58-76 deg) and the fingers wind up",
    "peg_insertion": "0/20 (19 peg_dropped, 1 gave_up). Seeds 0, 1: align passes on the seen error (< 0.8 mm) 2 mm "
                     "off the hole (1.5 mm clearance); the scrape in the hole reads as an unexpected load (39-66 "
                     "stops), the peg goes in tilted 10-17 deg and slips from the pinch, and the re-approach knocks a "
                     "peg off the table. Marking insert as pressing lets seeds 0, 1 seat the first peg; then the "
                     "opening thumb (43 mm below the tcp when open) strikes the next peg on the approach. Seeds 1, 2, "
                     "7, 11: a peg is off the table before the first grasp (approach0, descend0)",
    "charger_plugging": "13/20 (7 dropped, 6 of them after a not_done retry). Seed 2: align ends on the seen error "
                        "with the blades 2.3 mm off across their 1.5 mm thickness (0.6 mm clearance, 1.2 mm lead-in); "
                        "the seat's spiral stays inside its 4 mm tolerance and moves nothing, and a lateral push rolls "
                        "the plug about the pinch axis instead of sliding its tips. Lifting off to re-align and seat "
                        "again (twice) before the retry: 13/20 as well (seed 8 gained, 17 lost; reverted)",
    "syringe_pressing": "17/20 (2 knocked_off, 1 dropped). Seed 11: the fingers, pre-shaped ahead of the open thumb, "
                        "meet the barrel first and shove the 18 g syringe 8.5 mm along its rails before the thumb "
                        "catches it, and it falls out on the lift. The thumb pre-shaped like the fingers gives 19/20 "
                        "but makes the oracle drop it in the press (seeds 4, 16)",
}
#: task -> the measured cost above the budget (profile demos, docs/results_demos.md)
SLOW: dict[str, str] = {
    "cap_twisting": "28.3 CPU-s per success: 15 of 20 succeed, a 93 s demo (median) of ~20 twist cycles",
    "peg_insertion": "no successful demo",
    "charger_plugging": "10.0 CPU-s per success (8.4 in the run before, same outcomes): 13 of 20 succeed, at "
                        "6.5 CPU-s per attempt",
}


@cache
def _collect(task: str, tmp: str) -> dict:
    rows = collect_seeds(make_collector("kinesthetic"), task, PROFILE.collection_hand, SEEDS, f"{tmp}/{task}",
                         PROFILE.height, PROFILE.width)
    res = summarise(rows)
    print(f"\nkinesthetic {task}/{PROFILE.collection_hand}: {res['successes']}/{res['attempts']}, "
          f"failures {res['failures']}, {res['cpu_s_per_success']} CPU-s per success")
    return res


def _marked(known: dict[str, str]):
    return [pytest.param(t, marks=pytest.mark.xfail(reason=known[t], strict=True)) if t in known else t
            for t in NINE_TASKS]


@pytest.fixture(scope="module")
def tmp(tmp_path_factory) -> str:
    return str(tmp_path_factory.mktemp("demos"))


@pytest.mark.parametrize("task", _marked(SHORT))
def test_kinesthetic_xhand_collects_at_least_18_of_20(task, tmp):
    res = _collect(task, tmp)
    assert not {"", "unknown"} & set(res["failures"]), "every failure carries its reason"
    assert res["successes"] >= 18, res


@pytest.mark.parametrize("task", _marked(SLOW))
def test_100_demos_cost_at_most_15_cpu_minutes(task, tmp):
    res = _collect(task, tmp)
    assert res["cpu_s_per_success"] is not None and res["cpu_s_per_success"] <= CPU_S_PER_SUCCESS, res
