"""syringe_pressing: the plunger holds below break-loose and slides above it, water follows the
travel, every failure reason is reachable from a physical cause, the oracle presses it home."""

import mujoco
import numpy as np
import pytest

import benchmark.env as E
from collectors.oracle import command_to_action, run_oracle
from collectors.runner import SkillRunner


@pytest.fixture(scope="module")
def env():
    e = E.make("syringe_pressing", hand="xhand", render=False)
    yield e
    e.close()


def _run(env, seed, edit=None, after_lift=None, max_steps=400):
    """Run the task's own skill with phases edited by ``edit(skill)``; once the lift is done,
    ``after_lift(env, command)`` may change the command (e.g. open the hand)."""
    obs, _ = env.reset(seed=seed)
    w = env.world
    scene = env.task.perceive(w.model, w.data)
    p, r = w.arm.ee_pose(w.data)
    skill = env.task.skill(scene, w.hand)
    if edit is not None:
        edit(skill)
    names = [ph.name for ph in skill]
    run = SkillRunner(skill, w.hand, p, r)
    info = {"status": "running"}
    for _ in range(max_steps):
        scene = env.task.perceive(w.model, w.data)
        p, r = w.arm.ee_pose(w.data)
        cmd = run.step(scene, p, r, obs["fingertip_force"][:, 0])
        if after_lift is not None and (run.finished or run.index > names.index("lift")):
            after_lift(env, cmd)
        obs, _, term, trunc, info = env.step(command_to_action(env, cmd))
        if term or trunc:
            break
    return info["status"]


def test_plunger_holds_below_break_loose_and_slides_above(env):
    env.reset(seed=0)
    m, d = env.world.model, env.world.data
    t = env.task
    p = t.params
    sid, pid = m.body("syringe").id, m.body("plunger").id
    axis = d.xmat[sid].reshape(3, 3)[:, 0]
    for factor, moves in ((0.8, False), (1.5, True)):
        d.qpos[t.plunger_q] = 0.0
        d.qvel[:] = 0.0
        # equal and opposite along the axis: the thumb on the plunger, the fingers on the barrel
        d.xfrc_applied[pid, :3] = factor * p.break_loose * axis
        d.xfrc_applied[sid, :3] = -factor * p.break_loose * axis
        mujoco.mj_step(m, d, nstep=250)                           # 0.5 s
        travel = t.travel(d)
        if moves:
            assert travel > 0.005, f"{factor * p.break_loose:.1f} N should move the plunger: {travel * 1e3:.2f} mm"
        else:
            assert travel < 3e-4, f"{factor * p.break_loose:.1f} N must not move it: {travel * 1e3:.2f} mm"
        water = t.perceive(m, d).values["water_expelled_ml"]
        assert water == pytest.approx(travel * np.pi * p.bore**2 * 1e6)
    d.xfrc_applied[[sid, pid]] = 0.0


def test_barrel_slips_when_the_thumb_overpowers_the_fingers(env):
    def weak_fingers(skill):
        for ph in skill:
            if ph.name in ("press", "hold"):
                ph.grip_force = np.array([20.0, 1.0, 1.0, 0.0, 0.0])
    assert _run(env, 0, weak_fingers) == "barrel_slipped"


def test_dropped_when_the_hand_opens_after_the_lift(env):
    def let_go(env, cmd):
        cmd.hand[:] = env.hand.open_ctrl
        cmd.forces[:] = 0.0
    assert _run(env, 1, after_lift=let_go) == "dropped"


def test_knocked_off_when_pushed_off_the_rack_before_the_lift():
    """A sideways shove (the arm sweeping through the rack) moves the barrel off its rails."""
    e = E.make("syringe_pressing", hand="xhand", render=False)
    obs, _ = e.reset(seed=2)
    hold = np.concatenate([obs["ee_pose"], e.hand.open_ctrl, np.zeros(5)])
    m, d = e.world.model, e.world.data
    sid = m.body("syringe").id
    _, _, term, _, info = e.step(hold)
    assert not term and info["status"] == "running"        # resting in the rack is not knocked off
    side = d.xmat[sid].reshape(3, 3)[:, 1]
    d.xfrc_applied[sid, :3] = 2.0 * side + [0, 0, 0.5]      # ~7 g of sideways push on a 18 g syringe
    for _ in range(10):
        _, _, term, _, info = e.step(hold)
        if term:
            break
    assert term and info["status"] == "knocked_off"
    e.close()


def test_timeout_when_the_syringe_is_left_alone():
    e = E.make("syringe_pressing", hand="xhand", render=False, task_params={"max_duration_s": 1.0})
    obs, _ = e.reset(seed=2)
    hold = np.concatenate([obs["ee_pose"], e.hand.open_ctrl, np.zeros(5)])
    info = {}
    for _ in range(20):
        obs, _, term, trunc, info = e.step(hold)
        if term or trunc:
            break
    assert trunc and info["status"] == "timeout"
    e.close()


def test_oracle_presses_the_plunger_home(env):
    r = run_oracle(env, 3)
    assert r.success, r.status
    v = env.task.perceive(env.world.model, env.world.data).values
    assert v["plunger_travel"] >= env.task.params.success_travel
    # while lifting, the pinch stayed below break-loose: the plunger had not moved before the press
    lift = np.flatnonzero(r.phase == 3)
    assert r.fingertip_force[lift, 0].max() < env.task.params.break_loose
