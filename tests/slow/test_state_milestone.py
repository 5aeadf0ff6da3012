"""Slow check (not run by ``make test``; ~20 min per task on one CPU core): the state-mode milestone
of the policy recipe (issue 17). Bottle, cup and egg picking, each from 100 oracle attempts with
DART noise on the reach, trained within 15 CPU-minutes, succeed on at least 16 of 20 held-out seeds.

The run is ``kinedex-bench policy-check`` with the recipe and the per-task DART noise of the
``state`` profile (``benchmark.app.pipeline.profiles``), as ``docs/policy_check.md`` records it.
Tasks whose measured run misses the bar are strict xfails that carry the measurement, so the
marker must go the day the recipe meets it.

Run: ``MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python -m pytest tests/slow/test_state_milestone.py -q -s``
"""

import json

import pytest

from benchmark.app.pipeline.profiles import get_profile

pytestmark = pytest.mark.slow

PROFILE = get_profile("state")
#: task -> the measurement that misses the bar (docs/policy_check.md); empty when every task meets it
KNOWN_SHORT: dict[str, str] = {
    "cup_picking": "measured 15/20 with this recipe (3 timeout, 2 crushed; 15.3 CPU-min beside other jobs); "
                   "receding chunks 7/20, and without the object offsets 1/20 (14 crushed: grasps 5-25 mm off)",
    "egg_picking": "measured 8/20 with this recipe (8 dropped, 2 cracked, 2 timeout; 12.9 CPU-min); 7/20 on demos "
                   "without contact noise; receding chunks without the offsets 1/20 (12 cracked)",
}


def policy_check_args(task: str) -> list[str]:
    """policy-check's command line for ``task`` with the state profile's recipe."""
    r = dict(PROFILE.policy_overrides)
    noise = PROFILE.state_collector_params[task]
    sets = [f"{k}={json.dumps(list(v) if isinstance(v, tuple) else v)}" for k, v in r.items()
            if k not in ("image_shape", "batch_size", "lr", "warmup_steps", "num_epochs")]
    args = ["--task", task, "--obs-mode", "state", "--demos", str(PROFILE.state_demos),
            "--demo-noise", str(noise["action_noise_m"]), "--demo-noise-contact", str(noise["action_noise_contact_m"]),
            "--epochs", str(r["num_epochs"]), "--batch-size", str(r["batch_size"]), "--lr", str(r["lr"]),
            "--warmup-steps", str(r["warmup_steps"]), "--trials", "20", "--eval-seed", "1000", "--skip-replay",
            "--skip-untrained"]
    for s in sets:
        args += ["--set", s]
    return args


@pytest.mark.parametrize("task", [pytest.param(t, marks=pytest.mark.xfail(strict=True, reason=KNOWN_SHORT[t]))
                                  if t in KNOWN_SHORT else t for t in PROFILE.state_tasks])
def test_state_policy_succeeds_16_of_20_within_15_cpu_minutes(task, tmp_path):
    from benchmark.app.policy_check import main

    res = main([*policy_check_args(task), "--out", str(tmp_path)])
    assert res["eval"]["trained"]["successes"] >= 16, res["eval"]
    assert res["train"]["cpu_s"] <= 15 * 60, "training budget: 15 CPU-minutes"
