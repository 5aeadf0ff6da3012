"""MuJoCo (the simulated robot) and Pinocchio (the CLIK model) read the same ``panda_<hand>.urdf``
and must agree on where every fingertip frame and the flange are, for arm and hand joints alike."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from benchmark.sim.robots import FINGERS, get_hand, urdf_path
from benchmark.sim.world import World, WorldConfig


@pytest.mark.parametrize("hand", ["xhand", "inspire"])
def test_fingertips_and_flange_agree(hand):
    w = World(None, WorldConfig(hand=hand, render=False))
    w.reset(0)
    m = w.model
    d = mujoco.MjData(m)
    pm = pin.buildModelFromUrdf(str(urdf_path(hand, with_arm=True)))
    pd = pm.createData()
    names = [pm.names[i] for i in range(1, pm.njoints)]
    assert len(names) == 19 and set(get_hand(hand).joint_names) <= set(names)
    mj_q = np.array([m.jnt_qposadr[m.joint(n).id] for n in names])
    pin_q = np.array([pm.idx_qs[pm.getJointId(n)] for n in names])
    lo, hi = pm.lowerPositionLimit[pin_q], pm.upperPositionLimit[pin_q]
    assert np.allclose(m.jnt_range[[m.joint(n).id for n in names]], np.stack([lo, hi], 1))
    bodies = [f"{hand}_{f}_tip" for f in FINGERS] + ["panda_flange"]
    frames = [pm.getFrameId(b, pin.FrameType.BODY) for b in bodies]
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(20):
        q = rng.uniform(lo, hi)      # mimic joints drawn independently: both load them as free joints
        d.qpos[:] = 0.0
        d.qpos[mj_q] = q
        mujoco.mj_kinematics(m, d)
        qp = pin.neutral(pm)
        qp[pin_q] = q
        pin.framesForwardKinematics(pm, pd, qp)
        for b, f in zip(bodies, frames):
            err = np.linalg.norm(d.xpos[m.body(b).id] - pd.oMf[f].translation)
            worst = max(worst, err)
            Rm = d.xmat[m.body(b).id].reshape(3, 3)
            assert np.allclose(Rm, pd.oMf[f].rotation, atol=1e-9)
    assert worst < 1e-9, worst
