"""``kinesthetic``: hand-over-hand teaching (KineDex). The operator "wears" the robot hand.

Arm: the arm's servos are off (``world.set_arm_enabled(False)``: gravity compensated, backdrivable).
Every control tick (100 Hz) a hook applies to the palm (``data.xfrc_applied``) the wrench of a
spring-damper from the operator's hand pose — the intended tcp pose of :class:`HumanOperator`
carried through the fixed grip on the back of the palm — with the human arm's endpoint stiffness
and damping (``arm_stiffness_n_per_m``, ``arm_damping_ns_per_m``, ``wrist_*``), plus the operator's
feedforward for the arm's inertia along the planned acceleration (``arm_internal_model``).

Fingers: the hand's actuators are passive (``world.set_hand_enabled(False)``); straps couple the
operator's fingers (four by the right hand, the thumb by the left) to the robot's finger joints as
joint-space spring-dampers (``data.qfrc_applied``, ``strap_*``) towards the joint configuration of
the operator's finger closure (the skill's synergy, extended past the pinch when pressing).

Feedback: direct view (small pose error, no delay) and touch: the operator feels the fingertip
forces (contact sensors) after the reflex latency and closes until the felt force reaches the
skill's grip force; an unexpected contact anywhere on the robot hand (``collision_detect_n``,
felt after the reflex latency while no contact is meant) makes the operator stop pushing and look
again (:class:`~collectors.operator.grip.ClosedLoopGrip`). The force on an object is
what the strap springs make of the finger flexion it resists.

Recording: cameras see the operator's forearms and hands (visual-only mocap bodies, group 5, names
``operator_*``) with per-frame masks. Action = measured NEXT tcp pose + measured actuated-joint
positions + measured fingertip normal forces (shifted by one step; the last repeats).
"""

from __future__ import annotations

import mujoco
import numpy as np

from benchmark.dataset import Episode
from benchmark.sim.geometry import mat_to_rotvec
from benchmark.sim.robots import get_hand

from .base import Collector
from .felt_load import FeltLoad, hand_geoms
from .operator.body import OperatorBodies
from .operator.grip import ClosedLoopGrip
from .operator.human import HumanCommand, HumanOperator
from .operator.perception import DelayBuffer, Senses, Snapshot, direct_senses
from .recording import Recorder, build_meta, fingertip_forces, pad_friction

DT = 0.01          # control tick (s)
LAMBDA_REG = 0.02  # 1/kg, 1/(kg m^2): caps the effective mass (inertia) the feedforward assumes at 50


def strap_map(model: mujoco.MjModel, hand) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joint targets of a finger closure: ``q = base + M @ closure`` over all hand joints, with
    the hand's couplings; returns (qadr, dofadr, base, M)."""
    names = list(hand.joint_names)
    n = len(names)
    base, M = np.zeros(n), np.zeros((n, 5))
    idx = {j: i for i, j in enumerate(names)}
    for a, lo, hi, f in zip(hand.actuators, hand.open_ctrl, hand.close_ctrl, hand.actuator_finger):
        i = idx[a.joint]
        base[i], M[i, f] = lo, hi - lo
    for joint, src, k, off in hand.couplings:
        base[idx[joint]] = k * base[idx[src]] + off
        M[idx[joint]] = k * M[idx[src]]
    qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in names])
    dof = np.array([model.jnt_dofadr[model.joint(j).id] for j in names])
    return qadr, dof, base, M


class KinestheticCoupling:
    """The 100 Hz hook: senses -> operator -> spring wrench on the palm and strap torques."""

    def __init__(self, world, params, human: HumanOperator, senses: Senses):
        m = world.model
        self.world, self.p, self.human, self.senses = world, params, human, senses
        self.task = world.task
        self.palm = m.body(world.hand.palm_body).id
        self.tcp_local = m.site_pos[m.site("tcp").id].copy()
        self.ipos = m.body_ipos[self.palm].copy()
        self.qadr, self.dof, self.base, self.M = strap_map(m, world.hand)
        self.jacp = np.zeros((3, m.nv))
        self.jacr = np.zeros((3, m.nv))
        self._J = np.zeros((6, m.nv))
        self._X = np.zeros((6, m.nv))
        self._v6 = np.zeros(6)
        self._v6s = np.zeros(6)
        self.tcp_site = m.site("tcp").id
        self.arm_dof = world.arm.dadr.copy()
        self.cmd: HumanCommand | None = None
        self.max_spring_m = 0.0
        self._last_t = -1.0
        self.broken = False
        self.hand_geom = hand_geoms(m, self.palm)
        self.felt_collision = DelayBuffer(1e-3 * params.reflex_latency_ms)
        # the held load reaches her through the strapped hand after her reflex latency, and it is
        # the load of the motion her hand makes at that instant (no command path)
        self.load = FeltLoad(world, params, 1e-3 * params.reflex_latency_ms, 1e-3 * params.reflex_latency_ms)
        self.stops_by_phase: dict[str, list[int]] = {}
        self._f6 = np.zeros(6)

    @property
    def phase(self) -> int:
        return -1 if self.cmd is None else int(self.cmd.phase)

    def snapshot(self) -> Snapshot:
        w = self.world
        m, d = w.model, w.data
        f = fingertip_forces(w)
        pos, rot = w.arm.ee_pose(d)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, self.tcp_site, self._v6s, 0)
        return Snapshot(float(d.time), self.task.perceive(m, d), pos, rot, f[:, 0].copy(),
                        np.hypot(f[:, 1], f[:, 2]), self._v6s[3:].copy())

    def __call__(self, world) -> None:
        m, d, p = world.model, world.data, self.p
        if d.time < self._last_t:          # MuJoCo reset an unstable state: the world reports sim_error
            self.broken = True
        self._last_t = float(d.time)
        if self.broken:
            self.release()
            return
        self.senses.push(self.snapshot())
        self.felt_collision.push(float(d.time), self.hand_contact(m, d))
        felt, net = self.felt_collision.get(float(d.time))
        if felt > p.collision_detect_n and not self.human.expects_contact:
            # she stops pushing into what the hand met: along the force it meets her hand comes back
            # to the robot hand, across it she keeps carrying the arm as she did
            self.human.stop(float(d.time), *world.arm.ee_pose(d), against=-net)
            self._count_stop(1)
        self.load.sense(float(d.time), d)
        self.load.command(float(d.time), np.zeros(3) if self.cmd is None else self.cmd.acc)
        if self.load.unexpected(float(d.time), self.human):
            self.human.stop(float(d.time), *world.arm.ee_pose(d), against=-self.load.residual)
            self._count_stop(0)
        cmd = self.cmd = self.human.tick(float(d.time), DT)
        # -- arm: spring-damper from the operator's hand to the palm (at its centre of mass)
        R_t = cmd.rot
        com_t = cmd.pos + R_t @ (self.ipos - self.tcp_local)
        com = d.xipos[self.palm]
        R = d.xmat[self.palm].reshape(3, 3)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, self.palm, self._v6, 0)
        w, v = self._v6[:3], self._v6[3:]
        err = com_t - com
        self.max_spring_m = max(self.max_spring_m, float(np.linalg.norm(err)))
        force = p.arm_stiffness_n_per_m * err + p.arm_damping_ns_per_m * (cmd.vel - v)
        torque = (p.wrist_stiffness_nm_per_rad * mat_to_rotvec(R_t @ R.T)
                  + p.wrist_damping_nms_per_rad * (cmd.angvel - w))
        if p.arm_internal_model > 0:
            ff = p.arm_internal_model * self.feedforward(m, d, com, cmd.vel, cmd.acc, cmd.angvel, cmd.angacc)
            force += ff[:3]
            torque += ff[3:]
        # human strength: the whole wrench is scaled down together (its direction kept)
        scale = min(1.0, p.max_hand_force_n / max(np.linalg.norm(force), 1e-9),
                    p.max_hand_torque_nm / max(np.linalg.norm(torque), 1e-9))
        force, torque = force * scale, torque * scale
        d.xfrc_applied[self.palm, :3] = force
        d.xfrc_applied[self.palm, 3:] = torque
        # -- fingers: straps towards the operator's finger configuration
        q_t = self.base + self.M @ cmd.closure
        d.qfrc_applied[self.dof] = (p.strap_stiffness_nm_per_rad * (q_t - d.qpos[self.qadr])
                                    - p.strap_damping_nms_per_rad * d.qvel[self.dof])

    def _count_stop(self, kind: int) -> None:
        """Tally a stop trigger by phase name: ``[load, contact]``."""
        ph = getattr(self.human, "phase", None)
        self.stops_by_phase.setdefault("-" if ph is None else ph.name, [0, 0])[kind] += 1

    def feedforward(self, m, d, com, vel, acc, angvel, angacc) -> np.ndarray:
        """The operator's internal model of the arm once adapted to it (Shadmehr & Mussa-Ivaldi
        1994): the wrench at the palm's centre of mass that gives the planned acceleration without
        rotating the hand — computed torque in operational space,
        ``F = Lambda (a - Jdot qdot + J M^-1 (c + D qdot_planned))`` with ``c`` the Coriolis forces
        and the weight of the hand's fingers (arm and palm are gravity compensated) and ``D`` the
        joints' viscous friction at the planned velocity. Never the held load: that is felt and
        corrected."""
        lam = self._inertia(m, d, com)
        J = self._J
        mujoco.mj_jacDot(m, d, self.jacp, self.jacr, com, self.palm)
        Jdot_qd = np.concatenate([self.jacp @ d.qvel, self.jacr @ d.qvel])
        tau = np.zeros(m.nv)
        tau[self.arm_dof] = (d.qfrc_bias - d.qfrc_gravcomp)[self.arm_dof]
        if np.any(vel) or np.any(angvel):
            Ja = J[:, self.arm_dof]
            qd = Ja.T @ np.linalg.solve(Ja @ Ja.T + 1e-6 * np.eye(6), np.concatenate([vel, angvel]))
            tau[self.arm_dof] += m.dof_damping[self.arm_dof] * qd
        a = np.concatenate([acc, angacc])
        return lam @ (a - Jdot_qd + self._X @ tau)

    def _inertia(self, m, d, com) -> np.ndarray:
        """Operational-space inertia (6, 6) at the palm's centre of mass ``com``; leaves the Jacobian
        in ``self._J`` and ``J M^-1`` in ``self._X``. Regularised like damped least squares: an
        operator never supplies the huge wrenches an ill-conditioned (near-singular) direction of
        the arm would need."""
        mujoco.mj_jac(m, d, self.jacp, self.jacr, com, self.palm)
        J = self._J
        J[:3], J[3:] = self.jacp, self.jacr
        mujoco.mj_solveM(m, d, self._X, J)                 # X = J M^-1 (M symmetric)
        return np.linalg.inv(J @ self._X.T + LAMBDA_REG * np.eye(6))

    def load_inertia(self, motion6) -> np.ndarray:
        """The wrench (6,) her hand applies to accelerate the arm by ``motion6`` ([m; rad] per s^2)
        now: what :class:`MotorSystem` plans her reaches within (``arm_internal_model`` of it)."""
        m, d = self.world.model, self.world.data
        return self.p.arm_internal_model * (self._inertia(m, d, d.xipos[self.palm]) @ np.asarray(motion6, float))

    def hand_contact(self, m, d) -> tuple[float, np.ndarray]:
        """What the teacher feels of a collision through the hand-over-hand grip: the total normal
        contact force on the robot hand from anything else (N) and the net contact force on it
        (N, world, (3,); its direction is where the obstacle pushes the hand)."""
        total, net = 0.0, np.zeros(3)
        hg = self.hand_geom
        for i in range(d.ncon):
            c = d.contact[i]
            a, b = hg[c.geom1], hg[c.geom2]
            if a != b:
                mujoco.mj_contactForce(m, d, i, self._f6)
                total += abs(self._f6[0])
                f = c.frame.reshape(3, 3).T @ self._f6[:3]     # world force of geom1 on geom2
                net += f if b else -f
        return total, net

    def release(self) -> None:
        d = self.world.data
        d.xfrc_applied[self.palm] = 0.0
        d.qfrc_applied[self.dof] = 0.0


class KinestheticCollector(Collector):
    name = "kinesthetic"

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._bodies: dict[str, OperatorBodies] = {}

    def scene_hooks(self, hand: str) -> list:
        bodies = self._bodies.setdefault(hand, OperatorBodies(get_hand(hand)))
        return [bodies]

    def env_kwargs(self) -> dict:
        return {"force_control": False}

    def collect(self, env, task_name: str, seed: int) -> Episode:
        self._check_env(env, task_name)
        env.reset(seed=seed)
        w = env.world
        m, d = w.model, w.data
        bodies = self._bodies.get(w.hand.name) or OperatorBodies(w.hand)
        op = self.operator
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x4B494E]))
        senses = direct_senses(op, rng)
        grip = ClosedLoopGrip(op, friction=pad_friction(m))
        p0, r0 = w.arm.ee_pose(d)
        human = HumanOperator(op, rng, env.task, w.hand, senses, grip, p0, r0, t0=w.time, coupled=True)
        coupling = KinestheticCoupling(w, op, human, senses)
        human.motor.load_inertia = coupling.load_inertia     # she moves the robot arm, within her strength
        rec = Recorder(env, bodies)
        rec.start()
        rec.frame(-1)
        w.set_arm_enabled(False)
        w.set_hand_enabled(False)
        w.control_hooks.append(coupling)
        status = "running"
        try:
            while True:
                status = w.advance()
                rec.frame(coupling.phase)
                human.outcome(w.time, status == "success")
                if status != "running":
                    break
                if human.gave_up:
                    status = _give_up_reason(env)
                    break
                if self.max_demo_s is not None and w.time >= self.max_demo_s - 1e-9:
                    status = "capped"
                    break
        finally:
            w.control_hooks.remove(coupling)
            coupling.release()
            w.set_arm_enabled(True)
            w.set_hand_enabled(True)
        success = status == "success"
        info = {**human.info(float(w.time)), "max_spring_stretch_m": coupling.max_spring_m,
                "load_stops": coupling.load.stops, "stops_by_phase": coupling.stops_by_phase}
        return Episode(rec.arrays(rec.measured_actions()),
                       build_meta(env, self, task_name, seed, success, status, float(w.time), info, rec))


def _give_up_reason(env) -> str:
    r = env.task.timeout_reason(env.world.model, env.world.data)
    return "gave_up" if r == "timeout" else r


__all__ = ["KinestheticCollector", "KinestheticCoupling", "pad_friction", "strap_map"]
