"""nut_tightening: the thread (pitch, self-locking, load-dependent friction), seating by the torque against the seat
(torque-tension), the nut coming off the bolt, one oracle episode. Wrenches are applied directly
with ``data.xfrc_applied`` (torque about world z: negative = clockwise seen from above)."""

from __future__ import annotations

import numpy as np
import pytest

import benchmark.env as E
from collectors.oracle import run_oracle


@pytest.fixture(scope="module")
def env():
    e = E.make("nut_tightening", hand="xhand", render=False)
    yield e
    e.close()


def _times_out(task: str) -> str:
    """Status after an episode of 0.5 s in which the robot only holds still."""
    e = E.make(task, hand="xhand", render=False, task_params={"max_duration_s": 0.5})
    e.reset(seed=0)
    w = e.world
    hold = np.concatenate([w.ee_pose(), w.hand.open_ctrl, np.zeros(5)])
    info = {"status": "running"}
    for _ in range(10):
        _, _, terminated, truncated, info = e.step(hold)
        if terminated or truncated:
            break
    e.close()
    return info["status"]


def _drive(env, wrench, seconds: float) -> str:
    w = env.world
    w.data.xfrc_applied[w.model.body("nut").id] = wrench
    status = "running"
    for _ in range(int(round(seconds * 10))):
        status = w.advance()
        if status != "running":
            break
    return status


def test_thread_pitch(env):
    env.reset(seed=0)
    t, d = env.task, env.world.data
    _drive(env, [0, 0, 0, 0, 0, -0.06], 0.1)                   # tighten: measure once it runs
    a0, h0 = t.screw.angle(d), t.face_height(d)
    _drive(env, [0, 0, 0, 0, 0, -0.06], 0.3)                   # ... and stop before the seat
    da, dh = t.screw.angle(d) - a0, t.face_height(d) - h0
    assert da > 1.0 and t.face_height(d) > 0.0005
    assert -dh / da * 2 * np.pi == pytest.approx(t.params.pitch, rel=0.05)


def test_thread_is_self_locking(env):
    """Below the running torque nothing turns; a 20 N push does not drive the nut down the thread."""
    env.reset(seed=0)
    t, d = env.task, env.world.data
    a0, h0 = t.screw.angle(d), t.face_height(d)
    _drive(env, [0, 0, 0, 0, 0, -0.6 * t.params.run_torque], 0.5)
    assert abs(t.screw.angle(d) - a0) < 0.01
    _drive(env, [0, 0, -20.0, 0, 0, 0], 0.5)
    assert abs(t.screw.angle(d) - a0) < 0.01 and h0 - t.face_height(d) < 0.0003
    assert not t.seated


def test_thread_friction_rises_with_the_axial_load(env):
    env.reset(seed=0)
    t, m = env.task, env.world.model
    _drive(env, [0, 0, -20.0, 0, 0, 0], 0.3)
    expected = t.params.run_torque + t.mu_len * 20.0
    assert m.dof_frictionloss[t.screw.hinge_v] == pytest.approx(expected, rel=0.15)
    assert m.dof_frictionloss[t.screw.hinge_v] > 1.5 * t.params.run_torque


def test_turning_against_the_seat_clamps_it_by_the_torque_tension_relation(env):
    """T = T_run + K d F: the torque against the seat is read from the thread's and the seat's constraint
    forces (the applied torque, at rest), and its preload is the clamp; too little torque does not
    seat it, pressing alone does not move it (test_thread_is_self_locking)."""
    t, d = env.task, env.world.data
    kd = t.params.nut_factor * 2 * t.params.bolt_radius
    env.reset(seed=0)
    t.params.seat_hold_s, hold = 100.0, t.params.seat_hold_s       # watch it settle, not the success
    try:
        _drive(env, [0, 0, 0, 0, 0, -0.06], 1.5)
        assert t.face_height(d) < t.params.seat_tol
        assert t.screw.stop_torque(d) == pytest.approx(0.06, rel=0.02)
        assert t.clamp(d) == pytest.approx(t.contact_clamp(d) + (0.06 - t.params.run_torque) / kd, rel=0.05)
        assert t.contact_clamp(d) < 1.0                             # the nut's weight: nothing presses it
    finally:
        t.params.seat_hold_s = hold
    env.reset(seed=0)
    assert _drive(env, [0, 0, 0, 0, 0, -(t.params.run_torque + 1.5 * t.params.seat_force * kd)], 2.0) == "success"
    # a torque whose clamp stays below seat_force: at the seat, tight, not seated
    env.reset(seed=0)
    assert _drive(env, [0, 0, 0, 0, 0, -(t.params.run_torque + 0.6 * t.params.seat_force * kd)], 3.0) == "running"
    assert t.face_height(d) < t.params.seat_tol and not t.seated
    assert t.clamp(d) < t.params.seat_force


def test_nut_unscrewed_off_the_bolt_is_dropped(env):
    env.reset(seed=0)
    t, d = env.task, env.world.data
    h0 = t.face_height(d)
    assert _drive(env, [0, 0, 0, 0, 0, 0.1], 0.3) == "running"        # counter-clockwise: loosen
    assert t.face_height(d) > h0 + 0.001
    assert _drive(env, [0, 0, 0, 0, 0, 0.1], 6.0) == "nut_dropped"    # ... past the end of the stud
    assert t.dropped and d.eq_active[t.screw.eq] == 0


def test_perceived_turns(env):
    env.reset(seed=2)
    t = env.task
    s = t.perceive(env.world.model, env.world.data)
    lo, hi = t.params.start_turns
    assert lo <= s.values["nut_turns_left"] <= hi


def test_running_out_of_time_is_timeout():
    assert _times_out("nut_tightening") == "timeout"


def test_oracle_tightens_the_nut(env):
    r = run_oracle(env, 4)
    assert r.status == "success"
    s = env.task.perceive(env.world.model, env.world.data)
    assert s.values["nut_height"] < env.task.params.seat_tol
