"""Forward kinematics of the robot hands alone (Pinocchio on ``<hand>.urdf``), palm frame.

The URDF's ``mimic`` joints are loaded as independent joints (as MuJoCo and placo do); the
couplings of ``HandSpec.couplings`` are applied by ``full_q``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from benchmark.sim.robots import FINGERS, HandSpec, get_hand, urdf_path


def as_spec(hand: str | HandSpec) -> HandSpec:
    return get_hand(hand) if isinstance(hand, str) else hand


def tip_frame_names(spec: HandSpec) -> tuple[str, ...]:
    """Fingertip keypoint frames ``<hand>_<finger>_tip``, thumb first."""
    return tuple(f"{spec.name}_{f}_tip" for f in FINGERS)


class HandKinematics:
    """``q_full`` is the 12 hand joints in ``spec.joint_names`` order (rad); ``ctrl`` the actuator
    targets in ``spec.actuators`` order."""

    def __init__(self, hand: str | HandSpec):
        self.spec = as_spec(hand)
        self.model = pin.buildModelFromUrdf(str(urdf_path(self.spec.name, with_arm=False)))
        self.data = self.model.createData()
        self.q_idx = np.array([self.model.idx_qs[self.model.getJointId(j)] for j in self.spec.joint_names])
        self.lower = self.model.lowerPositionLimit[self.q_idx].copy()
        self.upper = self.model.upperPositionLimit[self.q_idx].copy()
        self.tip_ids = [self.model.getFrameId(n) for n in tip_frame_names(self.spec)]
        self.palm_id = self.model.getFrameId(self.spec.palm_body)
        jn = list(self.spec.joint_names)
        self.act_idx = np.array([jn.index(a.joint) for a in self.spec.actuators])
        self.act_lower = np.array([a.lower for a in self.spec.actuators])
        self.act_upper = np.array([a.upper for a in self.spec.actuators])
        self.coupling_idx = [(jn.index(j), jn.index(s), k, o) for j, s, k, o in self.spec.couplings]

    def full_q(self, q) -> np.ndarray:
        """12 joints from 12 joints (returned as a copy) or from ``n_act`` actuator targets (couplings applied)."""
        q = np.asarray(q, dtype=float)
        n = len(self.spec.joint_names)
        if q.shape == (n,):
            return q.copy()
        if q.shape != (self.spec.n_act,):
            raise ValueError(f"expected {n} joints or {self.spec.n_act} actuator targets, got shape {q.shape}")
        out = np.zeros(n)
        out[self.act_idx] = q
        for j, s, k, o in self.coupling_idx:
            out[j] = k * out[s] + o
        return out

    def actuators(self, q_full) -> np.ndarray:
        return np.asarray(q_full, dtype=float)[self.act_idx]

    def random_q(self, rng: np.random.Generator) -> np.ndarray:
        """A random configuration within the actuator limits, couplings applied."""
        return self.full_q(rng.uniform(self.act_lower, self.act_upper))

    def _fk(self, q_full):
        q = pin.neutral(self.model)
        q[self.q_idx] = q_full
        pin.framesForwardKinematics(self.model, self.data, q)

    def tip_vectors(self, q_full) -> np.ndarray:
        """Palm→fingertip vectors (5, 3) in the palm frame, m."""
        self._fk(q_full)
        palm = self.data.oMf[self.palm_id]
        return np.array([palm.actInv(self.data.oMf[i].translation) for i in self.tip_ids])

    def finger_lengths(self) -> np.ndarray:
        """Palm origin→tip distance of each finger with all joints at zero, m."""
        return np.linalg.norm(self.tip_vectors(np.zeros(len(self.spec.joint_names))), axis=1)


__all__ = ["HandKinematics", "as_spec", "tip_frame_names"]
