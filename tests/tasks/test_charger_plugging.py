"""charger_plugging: the socket's contact springs hold below the insertion force and give above
it, the slots admit aligned prongs only, both failure reasons are reachable, the oracle plugs in."""

import mujoco
import numpy as np
import pytest

import benchmark.env as E
from benchmark.tasks.common import set_free_pose, yaw_of
from collectors.oracle import run_oracle


@pytest.fixture(scope="module")
def env():
    e = E.make("charger_plugging", hand="xhand", render=False)
    yield e
    e.close()


def _hold(env, obs):
    return np.concatenate([obs["ee_pose"], env.hand.open_ctrl, np.zeros(5)])


def test_contact_springs_hold_below_and_give_above_half_the_insertion_force(env):
    env.reset(seed=0)
    m, d = env.world.model, env.world.data
    half = env.task.params.insertion_force / 2                      # per slot
    blk = m.body("socket_contact0").id
    q = env.task.block_q[0]
    for factor, moves in ((0.8, False), (1.3, True)):
        d.qpos[q] = 0.0
        d.qvel[:] = 0.0
        d.xfrc_applied[blk] = [0, 0, -factor * half, 0, 0, 0]
        mujoco.mj_step(m, d, nstep=250)                               # 0.5 s
        travel = -d.qpos[q]
        if moves:
            assert travel > 0.004, f"{factor * half:.1f} N should push the contact spring in, got {travel * 1e3:.2f} mm"
        else:
            assert travel < 2e-4, f"{factor * half:.1f} N must not move it, got {travel * 1e3:.2f} mm"
    d.xfrc_applied[blk] = 0.0


def _press_free_charger(env, seed, offset, force, duration=0.8):
    """Put the charger upright over the slots (``offset`` m off along the socket's x), its prong
    tips resting in the slot entries on the contact springs (or on the face when off), and press
    it down with a force ramped to ``force`` N over 0.3 s (a hand pushes, it does not hammer);
    returns the smaller prong depth (m)."""
    env.reset(seed=seed)
    m, d = env.world.model, env.world.data
    t = env.task
    so = t.body_pose(m, d, "socket")
    p = t.params
    rest = p.entry_depth - 0.0005 if offset == 0.0 else -0.0005
    pos = so.pos + so.mat @ np.array([offset, 0.0, p.face_height + p.prong_length - rest])
    set_free_pose(m, d, "charger", pos, yaw=yaw_of(so.mat))
    mujoco.mj_forward(m, d)
    cid = m.body("charger").id
    mujoco.mj_step(m, d, nstep=50)
    for k in range(int(duration * 500)):
        d.xfrc_applied[cid, 2] = -force * min(1.0, k / 150)
        mujoco.mj_step(m, d)
    d.xfrc_applied[cid] = 0.0
    return float(t.prong_depths(d).min())


def test_prongs_go_in_only_aligned_and_pushed_past_the_insertion_force(env):
    p = env.task.params
    assert _press_free_charger(env, 1, 0.0, 16.0) >= p.success_depth          # aligned, 16 N > 10 N
    stalled = _press_free_charger(env, 1, 0.0, 6.0)                           # aligned, below 10 N
    assert p.entry_depth - 0.001 < stalled < p.success_depth - 0.005, stalled
    assert _press_free_charger(env, 1, 0.003, 16.0) == 0.0                     # 3 mm off: blocked by the face


def test_dropped_after_leaving_the_dock(env):
    obs, _ = env.reset(seed=2)
    m, d = env.world.model, env.world.data
    set_free_pose(m, d, "charger", (0.62, -0.17, 0.15))
    mujoco.mj_forward(m, d)
    status = "running"
    for _ in range(20):
        obs, _, term, trunc, info = env.step(_hold(env, obs))
        status = info["status"]
        if term or trunc:
            break
    assert status == "dropped"


def test_misaligned_timeout_when_nothing_is_plugged_in():
    e = E.make("charger_plugging", hand="xhand", render=False, task_params={"max_duration_s": 1.0})
    obs, _ = e.reset(seed=3)
    info = {}
    for _ in range(20):
        obs, _, term, trunc, info = e.step(_hold(e, obs))
        if term or trunc:
            break
    assert trunc and info["status"] == "misaligned_timeout"
    e.close()


def test_oracle_plugs_the_charger_in(env):
    r = run_oracle(env, 4)
    assert r.success, r.status
    assert env.task.prong_depths(env.world.data).min() >= env.task.params.success_depth
    # the grip held the charger against the insertion force: the fingers pressed during the push
    assert r.fingertip_force[-5:, 0].mean() > 2.0


def test_a_replan_with_the_plug_in_hand_keeps_it():
    """Planned with the charger in its dock the skill starts by approaching it, open-handed; planned
    with it out of the dock in the hand (a retry after an insert that timed out) it starts at the
    carry, the pinch closed: the operator does not open her hand on the plug she holds."""
    from benchmark.tasks.base import Pose, SceneState

    e = E.make("charger_plugging", hand="xhand", render=False)
    e.reset(seed=0)
    t, hand = e.task, e.world.hand
    scene = t.perceive(e.world.model, e.world.data)
    first = t.skill(scene, hand).phases[0]
    assert first.name == "approach" and not np.any(first.closure)
    ch = scene.objects["charger"]
    up = Pose(ch.pos + np.array([0.12, 0.08, 0.05]), ch.quat)
    held = SceneState({**scene.objects, "charger": up,
                       "hand": Pose(up.pos + np.array([0.0, 0.0, 0.025]), scene.objects["hand"].quat)}, scene.values)
    first = t.skill(held, hand).phases[0]
    assert first.name == "carry" and np.all(first.closure[:3] > 0) and np.any(first.grip_force > 0)
    e.close()
