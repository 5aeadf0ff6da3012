"""cap_twisting: the thread (pitch, friction, release at the top), the bottle holder, failures, one
oracle episode. Forces are applied directly with ``data.xfrc_applied``; the arm stays at home."""

from __future__ import annotations

import numpy as np
import pytest

import benchmark.env as E
from benchmark.sim.geometry import axis_angle_mat, mat_to_quat
from benchmark.tasks.common import set_free_pose, tilt_deg
from collectors.oracle import run_oracle


@pytest.fixture(scope="module")
def env():
    e = E.make("cap_twisting", hand="xhand", render=False)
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


def _drive(env, body: str, wrench, seconds: float) -> str:
    w = env.world
    w.data.xfrc_applied[w.model.body(body).id] = wrench
    status = "running"
    for _ in range(int(round(seconds * 10))):
        status = w.advance()
        if status != "running":
            break
    return status


def test_thread_pitch_matches_lead(env):
    env.reset(seed=0)
    t, d = env.task, env.world.data
    a0, s0 = t.screw.angle(d), t.screw.rise(d)
    w = env.world
    w.data.xfrc_applied[w.model.body("cap").id] = [0, 0, 0, 0, 0, 0.32]     # counter-clockwise: unscrew
    while t.screw.angle(d) - a0 < 3.0:
        w.advance()
    assert not t.released
    lead = (t.screw.rise(d) - s0) / (t.screw.angle(d) - a0) * 2 * np.pi
    assert lead == pytest.approx(t.params.thread_lead, rel=0.05)


def test_thread_friction_holds_below_and_turns_above(env):
    env.reset(seed=0)
    _drive(env, "cap", [0, 0, 0, 0, 0, 0.8 * env.task.params.thread_torque], 1.0)
    assert abs(env.task.screw.angle(env.world.data)) < 0.01
    env.reset(seed=0)
    _drive(env, "cap", [0, 0, 0, 0, 0, 1.3 * env.task.params.thread_torque], 0.5)
    assert env.task.screw.angle(env.world.data) > 1.0


def test_tightening_is_blocked_by_the_closed_cap(env):
    env.reset(seed=0)
    _drive(env, "cap", [0, 0, 0, 0, 0, -1.0], 0.5)                          # clockwise: tighten further
    assert env.task.screw.angle(env.world.data) > -0.02


def test_thread_lets_go_at_the_top_and_the_cap_lifts_off(env):
    env.reset(seed=0)
    t, d = env.task, env.world.data
    _drive(env, "cap", [0, 0, 0, 0, 0, 0.35], 2.0)
    assert t.released and d.eq_active[t.screw.eq] == 0
    assert t.screw.angle(d) >= 2 * np.pi * t.params.thread_turns
    status = _drive(env, "cap", [0, 0, 0.2, 0, 0, 0], 2.0)                  # 0.2 N up, cap weighs 0.04 N
    assert status == "success"
    assert t.cap_lift(d) >= t.params.lift_height


def test_engaged_thread_holds_the_cap_on(env):
    """Pulled while the thread is engaged, the cap brings the bottle out of its holder."""
    env.reset(seed=0)
    t, d = env.task, env.world.data
    lift0 = t.cap_lift(d)
    status = _drive(env, "cap", [0, 0, 4.0, 0, 0, 0], 1.0)
    assert abs(t.cap_lift(d) - lift0) < 0.001
    assert status == "bottle_dropped"


def test_holder_keeps_the_bottle_upright_and_a_fallen_bottle_fails(env):
    """A side push at the shoulder only jams the bottle in its socket at a small tilt; a bottle
    lying tilted on the table (knocked out of the holder) is ``bottle_dropped``."""
    env.reset(seed=0)
    w, t = env.world, env.task
    bottle = w.model.body("bottle").id
    top = w.data.xpos[bottle] + np.array([0.0, 0.0, 0.12])
    f = np.array([3.0, 0.0, 0.0])
    assert _drive(env, "bottle", np.concatenate([f, np.cross(top - w.data.xipos[bottle], f)]), 0.5) == "running"
    assert tilt_deg(w.data.xmat[bottle].reshape(3, 3)) < t.params.tip_deg
    env.reset(seed=0)
    q = mat_to_quat(axis_angle_mat((0, 1, 0), np.radians(60)))
    set_free_pose(w.model, w.data, "bottle", (*(t.holder_xy + [0.12, 0.0]), 0.04), quat=q)
    assert _drive(env, "bottle", np.zeros(6), 0.3) == "bottle_dropped"


def test_running_out_of_time_is_timeout():
    assert _times_out("cap_twisting") == "timeout"


def test_perceived_scene_exposes_the_cap(env):
    env.reset(seed=1)
    s = env.task.perceive(env.world.model, env.world.data)
    assert {"cap", "bottle", "hand"} <= set(s.objects)
    assert s.values["cap_angle"] == pytest.approx(0.0, abs=1e-6) and s.values["cap_free"] == 0.0


def test_oracle_unscrews_and_lifts_the_cap(env):
    r = run_oracle(env, 3)
    assert r.status == "success"
    s = env.task.perceive(env.world.model, env.world.data)
    assert s.values["cap_angle"] >= 2 * np.pi * env.task.params.thread_turns
    # several regrasp cycles: the hand opened and closed again more than three times
    closed = r.fingertip_force[:, 0] > 0.4
    assert np.count_nonzero(np.diff(closed.astype(int)) == 1) > 3
