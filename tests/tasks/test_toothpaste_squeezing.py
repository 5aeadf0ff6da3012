"""toothpaste_squeezing: the snap latch holds below its torque and the lid flips open above it,
paste flows only with the lid open and a squeeze above the threshold (faster the harder), every
failure reason is reachable, the oracle puts paste on the brush."""

import numpy as np
import pytest

import benchmark.env as E
from collectors.oracle import command_to_action, run_oracle
from collectors.runner import SkillRunner


@pytest.fixture(scope="module")
def env():
    e = E.make("toothpaste_squeezing", hand="xhand", render=False)
    yield e
    e.close()


def _run(env, seed, edit=None, after=None, max_steps=500):
    """Run the task's own skill, phases edited by ``edit(skill)``; ``after(name)`` -> True stops
    the episode once the phase called ``name`` has finished. Returns the final status."""
    obs, _ = env.reset(seed=seed)
    w = env.world
    scene = env.task.perceive(w.model, w.data)
    p, r = w.arm.ee_pose(w.data)
    skill = env.task.skill(scene, w.hand)
    if edit is not None:
        edit(skill)
    run = SkillRunner(skill, w.hand, p, r)
    info = {"status": "running"}
    for _ in range(max_steps):
        scene = env.task.perceive(w.model, w.data)
        p, r = w.arm.ee_pose(w.data)
        before = run.index
        cmd = run.step(scene, p, r, obs["fingertip_force"][:, 0])
        obs, _, term, trunc, info = env.step(command_to_action(env, cmd))
        if term or trunc:
            break
        if after is not None and run.index != before and after(skill.phases[before].name):
            break
    return info["status"]


def _drop_cap_phases(skill):
    skill.phases = [ph for ph in skill.phases if not ph.name.endswith("_cap") and ph.name != "retract"]


def test_snap_latch_holds_below_its_torque_and_the_lid_flips_open_above(env):
    t = env.task
    T = t.params.cap_snap_torque
    for factor, opens in ((0.7, False), (1.3, True)):
        env.reset(seed=0)
        m, d = env.world.model, env.world.data
        dof = m.jnt_dofadr[m.joint("lid_hinge").id]
        d.qfrc_applied[dof] = -factor * T                 # negative: the opening direction
        for _ in range(3):
            env.world.advance()                           # 0.3 s with the task's 100 Hz latch check
        d.qfrc_applied[dof] = 0.0
        for _ in range(5):
            env.world.advance()
        if opens:
            assert not d.eq_active[t.latch] and t.lid_angle_deg(d) >= t.params.open_deg
        else:
            assert d.eq_active[t.latch] and t.lid_angle_deg(d) < 1.0


def _paste_after_squeezing(env, grip):
    """Lid opened by the skill, then one second of squeezing at ``grip`` (thumb, index, middle, N)."""
    def edit(skill):
        for ph in skill:
            if ph.name == "squeeze":
                ph.grip_force = np.array([*grip, 0.0, 0.0])
                ph.done, ph.hold_s = None, 1.0
    _run(env, 0, edit, after=lambda name: name == "squeeze")
    return env.task.extruded_ml


def test_paste_flows_above_the_threshold_and_faster_when_squeezed_harder(env):
    thr = env.task.params.squeeze_threshold
    assert _paste_after_squeezing(env, (thr * 0.5, thr * 0.25, thr * 0.25)) == 0.0
    soft = _paste_after_squeezing(env, (12.0, 6.0, 6.0))
    hard = _paste_after_squeezing(env, (18.0, 9.0, 9.0))
    assert 0.0 < soft < hard


def test_cap_closed_timeout_no_paste_through_a_shut_lid():
    e = E.make("toothpaste_squeezing", hand="xhand", render=False, task_params={"max_duration_s": 15.0})
    assert _run(e, 1, _drop_cap_phases) == "cap_closed_timeout"
    assert e.task.released == 0 and e.task.squeeze > e.task.params.squeeze_threshold
    e.close()


def test_no_paste_when_the_squeeze_stays_below_the_threshold():
    e = E.make("toothpaste_squeezing", hand="xhand", render=False, task_params={"max_duration_s": 20.0})

    def gentle(skill):
        for ph in skill:
            if ph.name == "squeeze":
                ph.grip_force = np.array([3.0, 1.5, 1.5, 0.0, 0.0])
    assert _run(e, 2, gentle) == "no_paste"
    assert e.task.lid_open(e.world.data) and e.task.released == 0
    e.close()


def test_dropped_when_the_hand_opens_after_the_lift(env):
    def let_go(skill):
        i = [ph.name for ph in skill].index("lift")
        ph = skill.phases[i + 1]
        ph.closure = np.zeros(5)
        ph.grip_force = np.zeros(5)
    assert _run(env, 3, let_go) == "dropped"


def test_oracle_puts_paste_on_the_brush(env):
    r = run_oracle(env, 4)
    assert r.success, r.status
    t = env.task
    assert t.blobs_on_brush(env.world.data) >= t.params.blobs_needed and t.lid_open(env.world.data)
