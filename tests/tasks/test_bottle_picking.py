"""bottle_picking: the slosh mass behaves like the first sloshing mode, every failure reason is
reachable, the oracle succeeds."""

import mujoco
import numpy as np
import pytest

import benchmark.env as E
from benchmark.sim.geometry import axis_angle_mat, mat_to_quat
from collectors.oracle import run_oracle


@pytest.fixture(scope="module")
def env():
    e = E.make("bottle_picking", hand="xhand", render=False)
    yield e
    e.close()


def run_skill(env, seed, override=None, scene_edit=None):
    """The oracle loop with the test hooks of :func:`collectors.oracle.run_oracle`; the final status."""
    return run_oracle(env, seed, scene_edit=scene_edit, override=override).status


def _slosh_angle(model, data) -> float:
    a = model.jnt_qposadr[model.joint("bottle_slosh").id]
    q = data.qpos[a:a + 4]
    return float(2 * np.arctan2(np.linalg.norm(q[1:]), q[0]) * np.sign(q[2] if abs(q[2]) > 1e-12 else 1.0))


def test_bottle_weighs_200_g_and_the_slosh_pendulum_has_the_first_mode_frequency(env):
    p = env.task.params
    m, d = env.world.model, env.world.data
    env.reset(seed=0)
    root = m.body("bottle").id
    mass = sum(m.body_mass[b] for b in range(m.nbody) if m.body_rootid[b] == root)
    assert mass == pytest.approx(0.200, abs=0.002)
    # the slosh mass is the first mode's share of the water (~20% for this fill level)
    assert 0.1 < p.slosh_mass / p.water_mass < 0.35
    # tip the slosh pendulum by 8 deg about y and let it swing inside the standing bottle
    a = m.jnt_qposadr[m.joint("bottle_slosh").id]
    d.qpos[a:a + 4] = mat_to_quat(axis_angle_mat((0, 1, 0), np.radians(8)))
    mujoco.mj_forward(m, d)
    ang, t = [], []
    for _ in range(1000):                       # 2 s at 500 Hz, the hand and arm holding still
        mujoco.mj_step(m, d)
        ang.append(_slosh_angle(m, d))
        t.append(d.time)
    ang, t = np.array(ang), np.array(t)
    up = np.flatnonzero((ang[:-1] < 0) & (ang[1:] >= 0))   # upward zero crossings
    period = np.mean(np.diff(t[up]))
    assert period == pytest.approx(2 * np.pi / p.slosh_omega, rel=0.05)
    assert 0.2 < period < 0.4                  # ~3-4 Hz for a 6 cm bottle
    # damped: the swing decays, but slowly (water sloshes for many cycles)
    first, last = np.abs(ang[:150]).max(), np.abs(ang[-150:]).max()
    assert 0.2 * first < last < 0.9 * first


def test_tilting_the_bottle_shifts_its_centre_of_mass_downhill(env):
    m, d = env.world.model, env.world.data
    env.reset(seed=0)
    task = env.task
    root = m.body("bottle").id
    bodies = [b for b in range(m.nbody) if m.body_rootid[b] == root]
    fa = m.jnt_qposadr[m.body("bottle").jntadr[0]]
    d.qpos[fa:fa + 3] = (0.5, 0.0, 0.25)            # in the air, out of reach of everything
    d.qpos[fa + 3:fa + 7] = mat_to_quat(axis_angle_mat((1, 0, 0), np.radians(25)))

    weight = 9.81 * sum(m.body_mass[b] for b in bodies)

    def com_in_bottle(steps):
        for _ in range(steps):
            # hold the shell still and tilted (carry the whole weight, or everything falls
            # together and the liquid feels no gravity)
            d.xfrc_applied[task.bid] = (0, 0, weight, 0, 0, 0)
            d.qvel[m.jnt_dofadr[m.body("bottle").jntadr[0]]:][:6] = 0
            d.qpos[fa:fa + 3] = (0.5, 0.0, 0.25)
            d.qpos[fa + 3:fa + 7] = mat_to_quat(axis_angle_mat((1, 0, 0), np.radians(25)))
            mujoco.mj_step(m, d)
        d.xfrc_applied[task.bid] = 0
        mujoco.mj_forward(m, d)
        c = sum(m.body_mass[b] * d.xipos[b] for b in bodies) / sum(m.body_mass[b] for b in bodies)
        R = d.xmat[task.bid].reshape(3, 3)
        return R.T @ (c - d.xpos[task.bid])

    c0 = com_in_bottle(0)
    c1 = com_in_bottle(1500)          # settled: the liquid's mass hangs plumb
    # tilted about +x, downhill is the bottle's -y... the slosh mass moves that way
    downhill = np.array([0.0, -np.sin(np.radians(25)), 0.0])
    shift = c1 - c0
    assert shift @ downhill > 0.5e-3            # mm-scale shift of the 200 g bottle's centre of mass
    assert abs(shift[0]) < 0.3e-3


def test_oracle_places_the_bottle_upright_in_the_zone(env):
    r = run_oracle(env, 0)
    assert r.success, r.status
    d = env.world.data
    task = env.task
    assert np.linalg.norm(d.xpos[task.bid][:2] - task.goal[:2]) < task.params.zone_radius
    assert task.check.tilt(d) < task.params.upright_deg
    assert task.check.free(d)
    # the grip held several newtons while carrying (the bottle weighs 2 N)
    assert r.fingertip_force[:, :3].sum(1).max() > 4.0


def test_opening_the_hand_while_carrying_drops_the_bottle(env, let_go):
    """Open the hand while carrying: ``dropped``, on every seed of three where the bottle was still
    held when the hand opened (the outcome of one seed must not rest on the solver build)."""
    runs = [let_go(env, s, "carry", 0.3) for s in (1, 2, 3)]
    held = [r for r in runs if r.status_at_release == "running"]
    assert len(held) >= 2, runs
    assert all(r.status == "dropped" for r in held), runs


def test_a_bottle_leaning_past_its_tipping_angle_falls_over_and_is_tipped(env):
    env.reset(seed=2)
    w = env.world
    m, d = w.model, w.data
    task = env.task
    # stand it on its bottom edge at 40 deg (tipping angle atan(R / h_com) ~ 30 deg), then let go
    fa = m.jnt_qposadr[m.body("bottle").jntadr[0]]
    R = axis_angle_mat((1, 0, 0), np.radians(40))
    r = task.params.radius
    d.qpos[fa:fa + 3] = d.qpos[fa:fa + 3] + R @ np.array([0.0, r, 0.0]) - np.array([0.0, r, 0.0])
    d.qpos[fa + 3:fa + 7] = mat_to_quat(R)
    d.qpos[fa + 2] += 0.002
    mujoco.mj_forward(m, d)
    hold = np.concatenate([w.ee_pose(), env.hand.open_ctrl, np.zeros(5)])
    for _ in range(30):
        _, _, term, _, info = env.step(hold)
        if term:
            break
    assert info["status"] == "tipped"
    assert task.check.tilt(d) > 60


def test_setting_it_down_outside_the_zone_is_misplaced(env):
    def wrong_zone(scene):
        scene.objects["zone"].pos[0] += 0.09
    assert run_skill(env, 3, scene_edit=wrong_zone) == "misplaced"


def test_doing_nothing_times_out():
    e = E.make("bottle_picking", hand="xhand", render=False, task_params={"max_duration_s": 0.5})
    obs, _ = e.reset(seed=0)
    hold = np.concatenate([obs["ee_pose"], e.hand.open_ctrl, np.zeros(5)])
    for _ in range(10):
        _, _, term, trunc, info = e.step(hold)
        if term or trunc:
            break
    assert trunc and info["status"] == "timeout"
