"""The force-matters mechanism on the minimal task: replaying measured positions without force."""

import numpy as np

import benchmark.env as E
from collectors.oracle import replay_measured_positions, run_oracle


def test_replaying_measured_positions_without_force_grips_less_and_fails():
    env = E.make("free_object", render=False)
    r = run_oracle(env, 0)
    assert r.success
    status, forces = replay_measured_positions(env, 0, r)
    assert forces.shape[1] == 5 and len(forces) >= len(r.actions)
    held = r.fingertip_force.sum(1) > 1.0
    assert held.any()
    ratio = forces[:len(r.actions)][held].sum(1).mean() / r.fingertip_force[held].sum(1).mean()
    assert ratio < 0.5, ratio
    assert status != "success"
    assert np.isfinite(forces).all()
