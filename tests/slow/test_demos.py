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
SHORT: dict[str, str] = {}
#: task -> the measured cost above the budget
SLOW: dict[str, str] = {}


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
