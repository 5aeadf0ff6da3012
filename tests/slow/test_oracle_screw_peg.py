"""Slow checks for cap_twisting, nut_tightening and peg_insertion (not run by ``make test``):

* the oracle succeeds on every one of seeds 0..19 for every task and hand it is meant for (the
  README's claim);
* ``peg_insertion`` needs force: replaying a successful oracle episode with the hand part of
  each action replaced by the *measured* joint positions it recorded and no force targets grips
  markedly less (mean thumb + index + middle normal force in the phases that carry a grip-force
  target) and fails most of the time;
* an oracle episode simulates at least 10x faster than real time (printed; the assertion keeps
  a margin for a busy machine).

Run: ``MUJOCO_GL=egl .venv/bin/python -m pytest tests/slow/test_oracle_screw_peg.py -q -s``
"""

import time

import numpy as np
import pytest

import benchmark.env as E
from collectors.oracle import replay_measured_positions, run_oracle

SEEDS = range(20)
#: cap twisting is meant for both hands; nut and peg for the xhand, the inspire runs are reported too
CASES = [("cap_twisting", "xhand"), ("cap_twisting", "inspire"), ("nut_tightening", "xhand"),
         ("nut_tightening", "inspire"), ("peg_insertion", "xhand"), ("peg_insertion", "inspire")]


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


def _holding(env, seed) -> np.ndarray:
    """Per phase index: does the phase command a grip force (the peg is held)?"""
    env.reset(seed=seed)
    w = env.world
    skill = env.task.skill(env.task.perceive(w.model, w.data), w.hand)
    return np.array([bool(np.any(np.asarray(p.grip_force) > 0)) for p in skill.phases])


@pytest.mark.slow
def test_pegs_need_force_replayed_positions_grip_less_and_fail():
    env = E.make("peg_insertion", hand="xhand", render=False)
    ratios, fails, reasons = [], 0, []
    for seed in SEEDS:
        r = run_oracle(env, seed)
        if not r.success:
            continue
        holding = _holding(env, seed)
        hold = np.array([p >= 0 and holding[p] for p in r.phase])
        status, forces = replay_measured_positions(env, seed, r)
        T = min(len(forces), len(hold))
        grip_oracle = r.fingertip_force[:T][hold[:T], :3].sum(1).mean()
        grip_replay = forces[:T][hold[:T], :3].sum(1).mean()
        ratios.append(grip_replay / grip_oracle)
        fails += status != "success"
        reasons.append(status)
    n = len(ratios)
    print(f"\npeg_insertion/xhand position replay without force: grip ratio {np.mean(ratios):.3f} "
          f"(min {np.min(ratios):.3f}, max {np.max(ratios):.3f}), failed {fails}/{n}, {sorted(set(reasons))}")
    assert n == len(SEEDS)
    assert np.mean(ratios) < 0.3
    assert fails == n                      # docs/results.md: every position replay fails
