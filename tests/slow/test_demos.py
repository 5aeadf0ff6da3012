"""Slow check (not run by ``make test``; ~20 CPU-minutes): the policy study's demonstrations
(issue 16). Kinesthetic teaching with the XHand succeeds on at least 18 of 20 attempts (seeds
0-19, 48x64) on each of the nine tasks and on at least 16 of 20 on seeds 40000-40019, which no
mechanism was traced on; and 100 successful demonstrations of a task cost at most 15 CPU-minutes
(9 CPU-s per success, every attempt's cost, failed ones too).

The same counts and costs come from ``kinedex-bench bench --profile demos``
(``docs/results_demos.md``, the collection table's "CPU s/demo") and ``--profile demos_unseen``
(``docs/results_demos_unseen.md``). Tasks whose measured run misses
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
UNSEEN = get_profile("demos_unseen")         # the same attempts on seeds 40000-40019
CPU_S_PER_SUCCESS = 15 * 60 / 100

#: task -> the measured count below 18/20 and its traced mechanism (docs/results_demos.md)
SHORT: dict[str, str] = {
    "peg_insertion": "14/20 (3 gave_up, 3 peg_dropped; 10/20 at 4729977 before the release relaxed the thumb, "
                     "6/20 before the seat's search). Every failure retries 'slipped'. Traced at a913d46 (seeds 1, "
                     "5, 8, 15): the three pads pinch the peg; it turns against them in lift and carry, by up to "
                     "40 deg in 2.7 s under a tenth of their torsional friction (MuJoCo's soft-friction creep: 4 "
                     "deg with SceneConfig.noslip_iterations=5). The middle pad loses the peg, its link pushes on, "
                     "and the peg squirts out between thumb and index",
    "charger_plugging": "16/20 (3 dropped, 1 misaligned_timeout). Traced at 0f251c1: with the 20 N press seed 9 "
                        "goes in; seed 18's seat ends with the prongs on the face (depth 0 through the insert), "
                        "and pushing harder slides the plug 8 mm in the pinch; the retries time out again and the "
                        "plug is dropped. At 2a924ca: align ends on the seen error with the blades 2.3 mm off "
                        "across their 1.5 mm thickness (0.6 mm clearance)",
    "syringe_pressing": "17/20 (1 dropped, 1 barrel_slipped, 1 knocked_off). Traced at 2a924ca (seed 11): the "
                        "fingers, pre-shaped ahead of the open thumb, meet the barrel first and shove the 18 g "
                        "syringe along its rails before the thumb catches it",
}
#: task -> the measured cost above the budget (profile demos, docs/results_demos.md; its runs shared the
#: two cores with other jobs, so their CPU figures are high: nut 13.2 there, 7.9 alone; charger 9.6
#: there, 8.8 alone at 0f251c1, within the budget)
SLOW: dict[str, str] = {
    "cap_twisting": "25.9 CPU-s per success (profile demos at 4729977, cores shared): 18 of 20 succeed, an 89 s "
                    "demo (median) of ~20 twist cycles",
    "peg_insertion": "41.0 CPU-s per success (profile demos at a913d46, cores shared): 14 of 20 succeed, "
                     "a 58 s demo (median) of four pegs; failed attempts run to the give-up time",
}


@cache
def _collect(task: str, tmp: str, seed0: int = PROFILE.collect_seed0) -> dict:
    seeds = range(seed0, seed0 + PROFILE.collection_attempts)
    rows = collect_seeds(make_collector("kinesthetic"), task, PROFILE.collection_hand, seeds,
                         f"{tmp}/{task}_{seed0}", PROFILE.height, PROFILE.width)
    res = summarise(rows)
    print(f"\nkinesthetic {task}/{PROFILE.collection_hand}, seeds {seed0}+: {res['successes']}/{res['attempts']}, "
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


#: task -> the measured count below 16/20 on the unseen seeds and its mechanism (docs/results_demos_unseen.md)
UNSEEN_SHORT: dict[str, str] = {
    "peg_insertion": "11/20 on seeds 40000-40019 (3 gave_up, 6 peg_dropped; profile demos_unseen at a913d46; "
                     "13/20 at dbd6512): every failure retries 'slipped', the creeping pinch as on seeds 0-19",
}


@pytest.mark.parametrize("task", _marked(UNSEEN_SHORT))
def test_kinesthetic_xhand_collects_at_least_16_of_20_on_unseen_seeds(task, tmp):
    res = _collect(task, tmp, UNSEEN.collect_seed0)
    assert not {"", "unknown"} & set(res["failures"]), "every failure carries its reason"
    assert res["successes"] >= 16, res
