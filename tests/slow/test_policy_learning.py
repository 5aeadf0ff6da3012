"""Slow check (not run by ``make test``; ~40 min on one CPU core): the policy learns a task.

A run of ``kinedex-bench policy-check`` (benchmark/app/policy_check.py): oracle demonstrations of bottle_picking (XHand,
48x64), the ``full`` variant trained with the ``quick`` preset, evaluated against the same
configuration trained for 0 steps on the same paired seeds (disjoint from the demo seeds), with
the eval stage's temporal ensembling and the task's own time limit. Asserts that training lowers
the loss and that the trained policy succeeds more often than the untrained one; the force-tracking
numbers (with and without force control) are printed and written, not asserted. The settings
are those of the measured run in the README (20 demos, 8000 steps, 30 paired seeds from 1000:
trained 2/30, untrained 0/30).

Run: ``MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python -m pytest tests/slow/test_policy_learning.py -q -s``
"""

import json

import pytest

pytestmark = pytest.mark.slow

def test_trained_policy_beats_untrained_on_bottle_picking(tmp_path):
    from benchmark.app.policy_check import main

    res = main(["--task", "bottle_picking", "--demos", "20", "--steps", "8000", "--lr", "5e-4",
                        "--trials", "30", "--eval-seed", "1000", "--out", str(tmp_path)])
    print(json.dumps({"eval": res["eval"], "loss": [res["train"]["loss_mean_first_20"],
                                                     res["train"]["loss_mean_last_20"]],
                      "force_tracking": {k: v["aggregate"] for k, v in res["force_tracking"].items()}},
                     indent=1, default=float))
    assert res["demos"]["successes"] >= 18
    assert res["train"]["loss_mean_last_20"] < 0.5 * res["train"]["loss_mean_first_20"]
    trained, untrained = res["eval"]["trained"]["successes"], res["eval"]["untrained"]["successes"]
    assert trained > untrained, res["eval"]
