"""Slow checks of the tool-use tasks (charger_plugging, toothpaste_squeezing, syringe_pressing):
the oracle's success over seeds 0..19 per hand, its real-time factor, and "force matters": a
successful episode replayed with the hand part replaced by the *measured* joint positions it
recorded and no force targets (what a kinesthetic recording without force-informed actions
gives) presses far less and fails most of the time.

    MUJOCO_GL=egl .venv/bin/python -m pytest tests/slow/test_oracle_tools.py -q -s
"""

import time

import numpy as np
import pytest

import benchmark.env as E
from collectors.oracle import replay_measured_positions, run_oracle

SEEDS = range(20)
CASES = [("charger_plugging", "xhand"), ("charger_plugging", "inspire"),
         ("syringe_pressing", "xhand"), ("syringe_pressing", "inspire"),
         ("toothpaste_squeezing", "xhand")]
FORCE_TASKS = ("charger_plugging", "toothpaste_squeezing", "syringe_pressing")

_RESULTS: dict = {}


def oracle_sweep(task: str, hand: str):
    """Oracle results of seeds 0..19 and the real-time factor (simulated s per s of this
    process's CPU time, i.e. on one core whatever else the machine runs), cached."""
    if (task, hand) not in _RESULTS:
        env = E.make(task, hand=hand, render=False)
        results, sim, wall = {}, 0.0, 0.0
        for s in SEEDS:
            t0 = time.process_time()
            r = run_oracle(env, s)
            wall += time.process_time() - t0
            sim += r.duration_s
            results[s] = r
        env.close()
        _RESULTS[task, hand] = (results, sim / wall)
    return _RESULTS[task, hand]


@pytest.mark.slow
@pytest.mark.parametrize("task,hand", CASES)
def test_oracle_succeeds_on_every_seed(task, hand):
    results, rtf = oracle_sweep(task, hand)
    ok = sum(r.success for r in results.values())
    fails = {s: r.status for s, r in results.items() if not r.success}
    print(f"\n{task} {hand}: oracle {ok}/20, real-time factor {rtf:.1f}x (CPU time), failures {fails}")
    assert ok == len(SEEDS), fails


@pytest.mark.slow
@pytest.mark.parametrize("task", FORCE_TASKS)
def test_force_matters(task):
    results, _ = oracle_sweep(task, "xhand")
    env = E.make(task, hand="xhand", render=False)
    ratios, statuses = [], []
    for s, r in results.items():
        if not r.success:
            continue
        status, f = replay_measured_positions(env, s, r)
        f = f[:len(r.actions)]      # forces over the recording
        holding = np.any(r.actions[:len(f), -5:] > 0, axis=1)      # steps with grip-force targets
        ratios.append(f[holding].sum(1).mean() / r.fingertip_force[:len(f)][holding].sum(1).mean())
        statuses.append(status)
    env.close()
    failed = sum(st != "success" for st in statuses)
    ratio = float(np.mean(ratios))
    print(f"\n{task}: replay without force failed {failed}/{len(statuses)}, grip force ratio {ratio:.3f}, "
          f"{dict(zip(*np.unique(statuses, return_counts=True)))}")
    assert ratio < 0.5
    assert len(statuses) == len(SEEDS) and failed == len(statuses)   # docs/results.md: every replay fails
