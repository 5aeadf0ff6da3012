"""Vector retargeting of a tracked human hand to the robot hand's actuator targets, with placo.

Per frame: the palm frame of the 21 keypoints (``human_hand.palm_frame``), the five wrist→fingertip
vectors in it, rotated into the robot palm frame (``align``; the identity, since the human model
and the robot hands share the palm convention), scaled per finger by ``scale`` (default
``finger_scales``: robot finger length / human finger length, both measured palm origin → tip
with every joint at zero), become the targets of five palm→tip relative-position tasks of a placo
``KinematicsSolver`` on ``<hand>.urdf`` (floating base masked, joint limits on, a small
regularisation task, optional posture task). Inspire's mimic joints are loaded by placo as
independent joints; each coupling q_mimic = k q_src + offset is a joint-space equality constraint
(two opposite half-spaces). The solver is warm-started from the previous frame and runs
``solves_per_frame`` QP solves (1–2 in streaming). Output: actuator targets (xhand 12 joints,
inspire 6 driving joints), clipped to the actuator limits, optionally filtered (``filters``).
"""

from __future__ import annotations

import numpy as np
import placo

from benchmark.sim.robots import HandSpec, urdf_path

from .human_hand import DEFAULT_HAND, HumanHandModel
from .human_hand import tip_vectors as human_tip_vectors
from .kinematics import HandKinematics, as_spec, tip_frame_names


def finger_scales(hand: str | HandSpec, model: HumanHandModel = DEFAULT_HAND) -> np.ndarray:
    """(5,) robot / human finger length, each the palm-origin→tip distance with all joints at zero."""
    return HandKinematics(hand).finger_lengths() / model.finger_lengths()


class VectorRetargeter:
    """Keypoints (21, 3) -> robot hand actuator targets (``spec.n_act``,), warm-started.

    ``scale``: None (``finger_scales``), a float or 5 floats. ``align``: rotation (3×3) taking
    human palm-frame vectors to the robot palm frame. ``posture_weight`` > 0 adds a joints task
    towards ``posture`` (12 joints or actuator targets; default the open hand) at that weight.
    ``output_filter``: anything callable on the actuator vector (``LowPass``, ``OneEuro``); the
    solver's warm start stays unfiltered.
    """

    def __init__(self, hand: str | HandSpec, *, scale=None, model: HumanHandModel = DEFAULT_HAND,
                 align=None, solves_per_frame: int = 2, regularization: float = 1e-6,
                 posture_weight: float = 0.0, posture=None, output_filter=None):
        self.spec = as_spec(hand)
        self.kin = HandKinematics(self.spec)
        self.model = model
        self.scale = (finger_scales(self.spec, model) if scale is None
                      else np.broadcast_to(np.asarray(scale, dtype=float), (5,)).copy())
        self.align = np.eye(3) if align is None else np.asarray(align, dtype=float)
        self.solves_per_frame = int(solves_per_frame)
        self.output_filter = output_filter

        self.robot = placo.RobotWrapper(str(urdf_path(self.spec.name, with_arm=False)),
                                        placo.Flags.ignore_collisions)
        self.solver = placo.KinematicsSolver(self.robot)
        self.solver.mask_fbase(True)
        self.solver.enable_joint_limits(True)
        jn = self.spec.joint_names
        self._qi = np.array([self.robot.get_joint_offset(j) for j in jn])
        self.palm = self.spec.palm_body
        self.tips = tip_frame_names(self.spec)
        self.tasks = [self.solver.add_relative_position_task(self.palm, t, np.zeros(3)) for t in self.tips]
        for i, t in enumerate(self.tasks):
            t.configure(f"tip_{i}", "soft", 1.0)
        self.reg_task = self.solver.add_regularization_task(regularization)
        self.posture_task = None
        if posture_weight > 0:
            p = self.kin.full_q(self.spec.open_ctrl if posture is None else posture)
            self.posture_task = self.solver.add_joints_task()
            self.posture_task.set_joints({j: float(v) for j, v in zip(jn, p)})
            self.posture_task.configure("posture", "soft", float(posture_weight))
        self.coupling_constraint = None
        if self.spec.couplings:
            nq = self.robot.model.nq
            A, b = [], []
            for joint, src, k, off in self.spec.couplings:
                row = np.zeros(nq)
                row[self.robot.get_joint_offset(joint)] = 1.0
                row[self.robot.get_joint_offset(src)] -= k
                A += [row, -row]
                b += [off, -off]
            self.coupling_constraint = self.solver.add_joint_space_half_spaces_constraint(np.array(A), np.array(b))
            self.coupling_constraint.configure("couplings", "hard")    # placo's default priority is soft
        self.lower, self.upper = self.kin.lower, self.kin.upper
        self.act_lower, self.act_upper = self.kin.act_lower, self.kin.act_upper
        self._last_ctrl: np.ndarray | None = None
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, q=None) -> None:
        """Warm start from ``q`` (12 joints or actuator targets; default the open hand); clears the filter.

        Straight fingers are singular for a palm→tip task (the finger's length does not change to
        first order), so a target just inside a straight finger's reach can take tens of solves
        to bend it; a moving target leaves that posture within a frame or two."""
        self._set_q(self.kin.full_q(self.spec.open_ctrl if q is None else q))
        self._last_ctrl = None
        if self.output_filter is not None and hasattr(self.output_filter, "reset"):
            self.output_filter.reset()

    def _set_q(self, q_full) -> None:
        state = self.robot.state.q.copy()
        state[self._qi] = np.clip(q_full, self.lower, self.upper)
        self.robot.state.q = state
        self.robot.update_kinematics()

    @property
    def q(self) -> np.ndarray:
        """The solver's current 12 hand joints (``spec.joint_names`` order), rad."""
        return self.robot.state.q[self._qi].copy()

    def tip_vectors(self) -> np.ndarray:
        """Robot palm→tip vectors (5, 3) at the current solution, palm frame, m."""
        self.robot.update_kinematics()
        Tp = np.linalg.inv(self.robot.get_T_world_frame(self.palm))
        return np.array([(Tp @ self.robot.get_T_world_frame(t))[:3, 3] for t in self.tips])

    # ------------------------------------------------------------------ retargeting
    def target_vectors(self, kp) -> np.ndarray:
        """The five task targets (5, 3), robot palm frame, m, for keypoints (21, 3)."""
        return self.scale[:, None] * (human_tip_vectors(kp) @ self.align.T)

    def retarget(self, kp, solves: int | None = None) -> np.ndarray:
        """Keypoints (21, 3), m, any frame -> actuator targets (n_act,), rad. Only the wrist, the
        index/middle/little MCPs and the tips are used; if any of them is non-finite or the palm
        frame is degenerate, the previous output is held (as after a QP failure)."""
        try:
            v = self.target_vectors(kp)
        except ZeroDivisionError:     # coincident keypoints: no palm frame
            return self._hold()
        return self.retarget_vectors(v, solves)

    def retarget_vectors(self, vectors, solves: int | None = None) -> np.ndarray:
        """Target palm→tip vectors (5, 3) in the robot palm frame (already scaled), m -> actuator targets."""
        vectors = np.asarray(vectors, dtype=float)
        if vectors.shape != (5, 3) or not np.all(np.isfinite(vectors)):
            return self._hold()
        for task, v in zip(self.tasks, vectors):
            task.target = v
        try:
            for _ in range(self.solves_per_frame if solves is None else solves):
                self.robot.update_kinematics()
                self.solver.solve(True)
        except RuntimeError:          # QP failure (C++ exception): back to the last output, hold it
            out = self._hold()
            self._set_q(self.kin.full_q(self._last_ctrl))
            return out
        state = self.robot.state.q
        q = state[self._qi]
        qc = np.clip(q, self.lower, self.upper)
        if not np.array_equal(q, qc):     # QP tolerance: keep the warm start inside the limits
            s = state.copy()
            s[self._qi] = qc
            self.robot.state.q = s
        ctrl = np.clip(qc[self.kin.act_idx], self.act_lower, self.act_upper)
        self._last_ctrl = ctrl
        return self.output_filter(ctrl) if self.output_filter is not None else ctrl.copy()

    def _hold(self) -> np.ndarray:
        if self._last_ctrl is None:
            self._last_ctrl = np.clip(self.kin.actuators(self.q), self.act_lower, self.act_upper)
        return self.output_filter(self._last_ctrl) if self.output_filter is not None else self._last_ctrl.copy()


__all__ = ["VectorRetargeter", "finger_scales", "human_tip_vectors"]
