"""Closed-loop inverse kinematics of the 7-DoF Panda with Pinocchio (the teleop arm path).

Model: ``panda_<hand>.urdf`` (the same file MuJoCo compiles), reduced to the arm by locking the 12
hand joints (``pinocchio.buildReducedModel``), plus an operational frame ``tcp`` on the palm at
``hand.tcp_offset`` with the palm's orientation — the MuJoCo site ``tcp``. Base = world (the URDF
root ``panda_link0`` sits at the MuJoCo world origin).

One iteration: e = [p* − p ; log3(R* Rᵀ)] (world frame, m and rad, the rotation part weighted by
``rot_weight``), each part clamped to ``max_pos_err`` / ``max_rot_err``; J the tcp Jacobian in
LOCAL_WORLD_ALIGNED (world axes, tcp origin); damped least squares, damping² = damping_min² +
damping_err·|e|² (Levenberg-Marquardt-like: large far from the target, vanishing at it) +
damping_max²·(1 − w/w0)² when the manipulability w = √det(J Jᵀ) drops below ``w0``; a secondary
motion z = posture pull to ``q_ref`` + joint-limit repulsion inside ``limit_margin`` of a limit,
projected on the task's null space, dq = z + J#(e − J z); the step is capped at ``max_step`` (rad,
inf-norm); joints the step would push through a limit are stopped there and removed from the
Jacobian for the rest of the step (active-set clamping), so q never leaves the limits.
Warm-start ``solve`` from the previous control step's solution; a few iterations per
step suffice at teleop rates.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from benchmark.sim.robots import HandSpec, panda, urdf_path

from .kinematics import as_spec

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class CLIK:
    def __init__(self, hand: str | HandSpec, *, q_ref=None, damping_min: float = 1e-3, damping_max: float = 0.02,
                 damping_err: float = 0.5, w0: float = 0.005, posture_gain: float = 0.05, limit_gain: float = 0.2,
                 limit_margin: float = 0.15, max_step: float = 0.3, max_pos_err: float = 0.1,
                 max_rot_err: float = 0.5, rot_weight: float = 1.0, tol: float = 1e-7):
        self.spec = as_spec(hand)
        full = pin.buildModelFromUrdf(str(urdf_path(self.spec.name, with_arm=True)))
        lock = [full.getJointId(j) for j in self.spec.joint_names]
        model = pin.buildReducedModel(full, lock, pin.neutral(full))
        palm = model.frames[model.getFrameId(self.spec.palm_body)]
        placement = palm.placement * pin.SE3(np.eye(3), np.asarray(self.spec.tcp_offset, dtype=float))
        self.frame_id = model.addFrame(pin.Frame("tcp", palm.parentJoint, placement, pin.FrameType.OP_FRAME))
        self.model = model
        self.data = model.createData()
        names = [model.names[i] for i in range(1, model.njoints)]
        if names != list(panda.JOINT_NAMES):
            raise RuntimeError(f"unexpected reduced joint order {names}")
        self.lower = model.lowerPositionLimit.copy()
        self.upper = model.upperPositionLimit.copy()
        self.q_ref = np.array(panda.HOME if q_ref is None else q_ref, dtype=float)
        self.damping_min, self.damping_max, self.damping_err, self.w0 = damping_min, damping_max, damping_err, w0
        self.posture_gain, self.limit_gain, self.limit_margin = posture_gain, limit_gain, limit_margin
        self.max_step, self.max_pos_err, self.max_rot_err = max_step, max_pos_err, max_rot_err
        self.rot_weight, self.tol = rot_weight, tol
        self._W = np.diag([1.0, 1.0, 1.0, rot_weight, rot_weight, rot_weight])
        self.last_error = np.zeros(6)
        self.last_iters = 0

    # ------------------------------------------------------------------ kinematics
    def fk(self, q) -> tuple[np.ndarray, np.ndarray]:
        """tcp position (3,), m, and rotation (3, 3) in the world for arm joints ``q`` (7,)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        M = self.data.oMf[self.frame_id]
        return M.translation.copy(), M.rotation.copy()

    def jacobian(self, q) -> np.ndarray:
        """(6, 7) tcp Jacobian [linear; angular], world axes at the tcp origin (LOCAL_WORLD_ALIGNED)."""
        return pin.computeFrameJacobian(self.model, self.data, np.asarray(q, dtype=float), self.frame_id, LWA).copy()

    def error(self, q, target_pos, target_rot) -> np.ndarray:
        """Unclamped task error [p* − p; log3(R* Rᵀ)] (6,), m and rad, world frame."""
        p, R = self.fk(q)
        return np.concatenate([np.asarray(target_pos) - p, pin.log3(np.asarray(target_rot) @ R.T)])

    def _limit_push(self, q):
        m = self.limit_margin
        lo, hi = self.lower + m, self.upper - m
        return np.where(q < lo, (lo - q) / m, 0.0) - np.where(q > hi, (q - hi) / m, 0.0)

    def _step(self, Jw, e, q) -> np.ndarray:
        """One damped least-squares step with the secondary motion in the null space; joints the
        step would push through a limit are stopped at it and dropped from the Jacobian, then the
        step is recomputed for the others (active-set clamping: a plain clamp would break the
        Newton step and can drive the arm away)."""
        ee = e @ e
        JJt = Jw @ Jw.T
        w = np.sqrt(max(np.linalg.det(JJt), 0.0))
        lam2 = self.damping_min ** 2 + self.damping_err * ee
        if w < self.w0:
            lam2 += self.damping_max ** 2 * (1.0 - w / self.w0) ** 2
        z = self.posture_gain * (self.q_ref - q) + self.limit_gain * self._limit_push(q)
        free = np.ones(7, dtype=bool)
        fixed_dq = np.zeros(7)
        for _ in range(7):
            Ja = Jw * free
            za = z * free
            r = e - Jw @ fixed_dq - Ja @ za
            dq = za + Ja.T @ np.linalg.solve(Ja @ Ja.T + lam2 * np.eye(6), r)
            s = np.max(np.abs(dq))
            if s > self.max_step:
                dq *= self.max_step / s
            dq = np.where(free, dq, fixed_dq)
            qn = q + dq
            out = free & ((qn < self.lower) | (qn > self.upper))
            if not out.any():
                return dq
            fixed_dq[out] = np.clip(qn[out], self.lower[out], self.upper[out]) - q[out]
            free &= ~out
        return np.clip(q + dq, self.lower, self.upper) - q

    # ------------------------------------------------------------------ solver
    def solve(self, q0, target_pos, target_rot, iters: int = 5) -> np.ndarray:
        """Arm joints (7,) moving the tcp towards (``target_pos`` (3,), m; ``target_rot`` (3, 3)),
        world frame, after at most ``iters`` iterations from ``q0`` (7,); always within the joint
        limits. ``last_error`` / ``last_iters`` describe the result."""
        q = np.clip(np.asarray(q0, dtype=float), self.lower, self.upper)
        tp = np.asarray(target_pos, dtype=float)
        tR = np.asarray(target_rot, dtype=float)
        model, data, fid = self.model, self.data, self.frame_id
        it = 0
        e = np.zeros(6)
        for it in range(1, iters + 1):
            J = pin.computeFrameJacobian(model, data, q, fid, LWA)
            M = data.oMf[fid]
            e = np.concatenate([tp - M.translation, pin.log3(tR @ M.rotation.T)])
            if e @ e < self.tol ** 2:
                it -= 1
                break
            ep, er = e[:3], e[3:] * self.rot_weight
            n = np.linalg.norm(ep)
            if n > self.max_pos_err:
                ep = ep * (self.max_pos_err / n)
            n = np.linalg.norm(er)
            if n > self.max_rot_err:
                er = er * (self.max_rot_err / n)
            q = np.clip(q + self._step(self._W @ J, np.concatenate([ep, er]), q), self.lower, self.upper)
        else:
            e = self.error(q, tp, tR)
        self.last_error = e
        self.last_iters = it
        return q


def tcp_target(kp, hand: str | HandSpec, T_world_tracker=None) -> tuple[np.ndarray, np.ndarray]:
    """The tcp pose target (position (3,), m; rotation (3, 3)), world frame, for tracked keypoints
    (21, 3) in the tracker frame: the human palm frame (``human_hand.palm_frame``, same axis
    convention as the robot palm) mapped by ``T_world_tracker`` (4×4, default identity: the
    collector's calibration of the operator's space into the robot's), with the wrist keypoint
    taken as the palm origin and the tcp at ``hand.tcp_offset`` in it."""
    from .human_hand import palm_frame

    spec = as_spec(hand)
    R, o = palm_frame(kp)
    if T_world_tracker is not None:
        T = np.asarray(T_world_tracker, dtype=float)
        R, o = T[:3, :3] @ R, T[:3, :3] @ o + T[:3, 3]
    return o + R @ np.asarray(spec.tcp_offset, dtype=float), R


__all__ = ["CLIK", "tcp_target"]
