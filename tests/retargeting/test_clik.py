"""Pinocchio CLIK for the Panda: Jacobian, convergence, joint limits, agreement with MuJoCo's tcp."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from benchmark.sim.robots import panda
from benchmark.sim.world import World, WorldConfig
from retargeting import CLIK, keypoints, tcp_target


def _rot(rng):
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))


@pytest.fixture(scope="module", params=["xhand", "inspire"])
def clik(request):
    return CLIK(request.param)


def test_jacobian_matches_finite_differences(clik):
    rng = np.random.default_rng(0)
    h = 1e-6
    for _ in range(5):
        q = rng.uniform(clik.lower, clik.upper)
        J = clik.jacobian(q)
        p0, R0 = clik.fk(q)
        Jn = np.zeros((6, 7))
        for i in range(7):
            dq = np.zeros(7)
            dq[i] = h
            pp, Rp = clik.fk(q + dq)
            pm, Rm = clik.fk(q - dq)
            Jn[:3, i] = (pp - pm) / (2 * h)
            Jn[3:, i] = pin.log3(Rp @ Rm.T) / (2 * h)
        assert np.abs(J - Jn).max() < 1e-6, np.abs(J - Jn).max()


def test_converges_to_reachable_targets(clik):
    """From 0.3 rad (std) away, away from singular postures (manipulability > 0.01): < 1 mm, < 0.01 rad."""
    rng = np.random.default_rng(1)
    done = 0
    while done < 15:
        qt = rng.uniform(clik.lower, clik.upper)
        J = clik.jacobian(qt)
        if np.sqrt(np.linalg.det(J @ J.T)) < 0.01:
            continue
        p, R = clik.fk(qt)
        q0 = np.clip(qt + rng.normal(0, 0.3, 7), clik.lower, clik.upper)
        q = clik.solve(q0, p, R, iters=150)
        e = clik.error(q, p, R)
        assert np.linalg.norm(e[:3]) < 1e-3 and np.linalg.norm(e[3:]) < 1e-2, (qt, q0, e)
        done += 1


def test_warm_started_tracking_few_iterations(clik):
    """A 5 cm circle at 0.5 Hz sampled at 30 Hz, 3 iterations per step: error < 0.1 mm throughout."""
    q = np.array(panda.HOME)
    p0, R0 = clik.fk(q)
    for k in range(60):
        w = 2 * np.pi * 0.5 * k / 30
        tp = p0 + 0.05 * np.array([np.cos(w) - 1, np.sin(w), 0.0])
        q = clik.solve(q, tp, R0, iters=3)
        assert np.linalg.norm(clik.last_error[:3]) < 1e-4


def test_joint_limits_always_respected(clik):
    rng = np.random.default_rng(2)
    for k in range(40):
        q0 = rng.uniform(clik.lower, clik.upper) if k % 2 else np.array(panda.HOME)
        target = rng.normal(0, 1.5, 3) if k % 4 < 2 else rng.uniform(-0.3, 0.9, 3)   # many unreachable
        q = clik.solve(q0, target, _rot(rng), iters=int(rng.integers(1, 60)))
        assert np.all(q >= clik.lower) and np.all(q <= clik.upper), q
        assert np.all(np.isfinite(q))


def test_tcp_frame_is_mujoco_tcp_site(clik):
    w = World(None, WorldConfig(hand=clik.spec.name, render=False))
    m = w.model
    d = mujoco.MjData(m)
    qadr = [m.jnt_qposadr[m.joint(n).id] for n in panda.JOINT_NAMES]
    sid = m.site("tcp").id
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(clik.lower, clik.upper)
        d.qpos[qadr] = q
        mujoco.mj_kinematics(m, d)
        p, R = clik.fk(q)
        assert np.abs(d.site_xpos[sid] - p).max() < 1e-9
        assert np.abs(d.site_xmat[sid].reshape(3, 3) - R).max() < 1e-9


def test_tcp_target_from_keypoints(clik):
    """A human palm posed where the robot palm is gives the robot's tcp pose; CLIK then stays put."""
    rng = np.random.default_rng(4)
    q = np.array(panda.HOME) + rng.normal(0, 0.2, 7)
    p, R = clik.fk(q)
    palm_origin = p - R @ np.asarray(clik.spec.tcp_offset)
    T = np.eye(4)
    T[:3, 3] = [0.1, -0.2, 0.3]                                   # tracker frame shifted from the world
    kp = keypoints(rng.uniform(0, 0.5, 21), (R, palm_origin - T[:3, 3]))
    tp, tR = tcp_target(kp, clik.spec, T)
    assert np.allclose(tp, p, atol=1e-12) and np.allclose(tR, R, atol=1e-12)
    q2 = clik.solve(q, tp, tR, iters=3)
    assert np.abs(q2 - q).max() < 1e-3
