"""Dry friction below its limit: a part pinched by two fingertip pads, under a torque well inside
their torsional friction, holds with MuJoCo's no-slip post-solve and creeps without it, the default
(``SceneConfig.noslip_iterations``: what the creep does to peg_insertion)."""

import mujoco
import numpy as np
import pytest

from benchmark.sim.scene import NOSLIP_HOLDS, PAD_CONDIM, PAD_FRICTION, PAD_SOLREF, SceneConfig, set_solver

SQUEEZE_N = 4.0            # per pad, the peg skill's thumb force
TILT_DEG = 20.0
PEG_R, PEG_HALF, DROP = 0.01, 0.04, 0.028    # the peg_insertion peg, pinched 28 mm above its centre


def _pinch(cfg: SceneConfig):
    spec = mujoco.MjSpec()
    set_solver(spec.option, cfg)
    for side in (-1, 1):
        body = spec.worldbody.add_body(name=f"pad{side}", pos=[side * (PEG_R + 0.0005), 0, 0])
        body.add_joint(name=f"slide{side}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0], damping=[5.0, 0, 0])
        pad = body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.003, 0.008, 0.008], pos=[side * 0.003, 0, 0],
                            mass=0.01)
        pad.friction, pad.condim, pad.priority, pad.solref = list(PAD_FRICTION), PAD_CONDIM, 1, list(PAD_SOLREF)
        act = spec.add_actuator(target=f"slide{side}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gear = [-side, 0, 0, 0, 0, 0]
    peg = spec.worldbody.add_body(name="peg")
    peg.add_freejoint()
    peg.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[PEG_R, PEG_HALF, 0], pos=[0, 0, -DROP], density=2700.0,
                 condim=4, friction=[0.8, 0.005, 0.0001])
    m = spec.compile()
    d = mujoco.MjData(m)
    a = np.radians(TILT_DEG)          # turned about the pinch axis: gravity pulls it back to hanging
    d.qpos[5:9] = [np.cos(a / 2), np.sin(a / 2), 0.0, 0.0]     # after the two slides: x y z, then w x y z
    d.ctrl[:] = SQUEEZE_N
    return m, d


def _turn_deg(cfg: SceneConfig, seconds: float = 2.0) -> float:
    m, d = _pinch(cfg)
    for _ in range(50):               # the squeeze builds up
        mujoco.mj_step(m, d)
    q0 = d.qpos[5:9].copy()
    while d.time < seconds:
        mujoco.mj_step(m, d)
    dq = np.empty(4)
    mujoco.mju_negQuat(dq, q0)
    mujoco.mju_mulQuat(dq, d.qpos[5:9], dq)
    return float(np.degrees(2 * np.arccos(min(1.0, abs(dq[0])))))


def test_the_gravity_torque_is_a_fraction_of_the_torsional_friction():
    torque = 2700.0 * np.pi * PEG_R**2 * 2 * PEG_HALF * 9.81 * DROP * np.sin(np.radians(TILT_DEG))
    assert torque < 0.1 * 2 * PAD_FRICTION[1] * SQUEEZE_N


def test_a_pinched_peg_holds_its_tilt_with_the_no_slip_solve_and_creeps_without():
    held = _turn_deg(SceneConfig(noslip_iterations=NOSLIP_HOLDS))
    crept = _turn_deg(SceneConfig())            # the default: the main solver alone
    assert held < 0.05
    assert crept > 0.2


@pytest.mark.parametrize("n", [0, NOSLIP_HOLDS])
def test_the_scene_builds_with_the_configured_no_slip_iterations(n):
    from benchmark.sim.robots import get_hand
    from benchmark.sim.scene import build_spec

    spec = build_spec(get_hand("xhand"), None, SceneConfig(noslip_iterations=n))
    assert spec.compile().opt.noslip_iterations == n


def test_the_pads_take_the_configured_sliding_friction():
    from benchmark.sim.robots import get_hand
    from benchmark.sim.scene import build_spec

    for mu in (PAD_FRICTION[0], 0.6):
        m = build_spec(get_hand("xhand"), None, SceneConfig(pad_friction=mu)).compile()
        assert np.allclose(m.geom("pad_thumb").friction, [mu, *PAD_FRICTION[1:]])
