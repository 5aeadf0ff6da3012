"""Slow checks for the pick-and-place tasks (not run by ``make test``):

* the oracle succeeds on every one of seeds 0..19 for every task and hand it is meant for (the
  README's claim);
* ``bottle_picking`` needs force: replaying a successful oracle episode with the hand part of
  each action replaced by the *measured* joint positions it recorded and no force targets (what
  a kinesthetic recording of positions alone would command) grips markedly less and fails most
  of the time;
* an oracle episode simulates at least 10x faster than real time (printed; a timed assertion
  with a wide margin only, the machine may be busy).

Run: ``MUJOCO_GL=egl .venv/bin/python -m pytest tests/slow/test_oracle_pick.py -q -s``
"""

import time

import numpy as np
import pytest

import benchmark.env as E
from collectors.oracle import replay_measured_positions, run_oracle

SEEDS = range(20)
CASES = [("bottle_picking", "xhand"), ("bottle_picking", "inspire"), ("cup_picking", "xhand"),
         ("cup_picking", "inspire"), ("egg_picking", "xhand"), ("egg_picking", "inspire")]
HOLD = ("lift", "carry", "lower")            # the phases in which the object hangs in the hand


def _phase_names(env, seed):
    env.reset(seed=seed)
    w = env.world
    return [p.name for p in env.task.skill(env.task.perceive(w.model, w.data), w.hand).phases]


@pytest.mark.slow
@pytest.mark.parametrize("task,hand", CASES)
def test_oracle_succeeds_on_every_seed(task, hand):
    env = E.make(task, hand=hand, render=False)
    results, sim, wall = [], 0.0, 0.0
    for seed in SEEDS:
        t0 = time.perf_counter()
        r = run_oracle(env, seed)
        wall += time.perf_counter() - t0
        sim += r.duration_s
        results.append(r.status)
    ok = results.count("success")
    print(f"\n{task}/{hand}: oracle {ok}/20, failures {[s for s in results if s != 'success']}, "
          f"{sim / wall:.0f}x real time")
    assert ok == len(SEEDS)
    assert sim / wall > 5.0          # >= 10x on an idle core; margin for a busy machine


@pytest.mark.slow
def test_bottle_needs_force_replayed_positions_grip_less_and_fail():
    env = E.make("bottle_picking", hand="xhand", render=False)
    ratios, fails, reasons = [], 0, []
    for seed in SEEDS:
        r = run_oracle(env, seed)
        if not r.success:
            continue
        names = _phase_names(env, seed)
        hold = np.array([p >= 0 and names[p] in HOLD for p in r.phase])
        grip = r.fingertip_force[hold][:, :3].sum(1).mean()
        status, f = replay_measured_positions(env, seed, r)
        m = min(len(f), len(hold))
        replay_grip = f[:m][hold[:m]][:, :3].sum(1).mean()
        ratios.append(replay_grip / grip)
        fails += status != "success"
        reasons.append(status)
    ratio = float(np.mean(ratios))
    print(f"\nbottle_picking/xhand replay without force: mean grip ratio {ratio:.3f}, "
          f"fails {fails}/{len(ratios)}: {sorted(set(reasons))}")
    assert len(ratios) == len(SEEDS)
    assert ratio < 0.3
    assert fails == len(ratios)            # docs/results.md: every position replay fails
