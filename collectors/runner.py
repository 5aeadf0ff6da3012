"""Executes a task's :class:`~benchmark.tasks.Skill` one policy step (0.1 s) at a time.

The runner is the shared, interface-free part of every operator: it walks the phases, moves a
commanded tcp towards each phase target at the phase speed, closes each finger until it feels
contact (guarded closing, so the recorded joint positions stop at the surface) and holds the
phase's grip force once in contact. What differs between the oracle and simulated humans (noisy
perception, delays, motor noise, feedback channels) wraps around it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from benchmark.sim.geometry import mat_to_rotvec, rotvec_to_mat
from benchmark.tasks import Percept, Phase, SceneState, Skill, closure_to_ctrl


@dataclass
class RunnerConfig:
    dt: float = 0.1                 # s, policy period
    close_rate: float = 1.2         # synergy units per s when closing (full closure in ~0.8 s)
    open_rate: float = 2.5          # synergy units per s when opening
    touch_force: float = 0.4        # N, fingertip normal force taken as contact
    ang_speed: float = 1.5          # rad/s, tcp rotation speed
    rot_tol: float = 0.08           # rad, orientation tolerance to count a target as reached


@dataclass
class Command:
    """One step's command: tcp pose (pos, rotation matrix), hand actuator targets, fingertip
    normal force targets (5,) N, and the phase index it belongs to (-1 when the skill ended)."""

    pos: np.ndarray
    rot: np.ndarray
    hand: np.ndarray
    forces: np.ndarray
    phase: int


class SkillRunner:
    def __init__(self, skill: Skill, hand, tcp_pos, tcp_rot, cfg: RunnerConfig | None = None):
        self.skill = skill
        self.hand = hand
        self.cfg = cfg or RunnerConfig()
        self.cmd_pos = np.asarray(tcp_pos, dtype=float).copy()
        self.cmd_rot = np.asarray(tcp_rot, dtype=float).copy()
        self.closure = np.zeros(5)
        self.index = 0
        self.phase_time = 0.0
        self.clock = 0.0             # s since the skill started
        self.reached_time = None
        self.timeouts: list[str] = []

    @property
    def finished(self) -> bool:
        return self.index >= len(self.skill)

    @property
    def phase(self) -> Phase | None:
        return None if self.finished else self.skill.phases[self.index]

    def _advance(self, reason: str | None = None) -> None:
        if reason:
            self.timeouts.append(reason)
        self.index += 1
        self.phase_time = 0.0
        self.reached_time = None

    def target(self, ph: Phase, scene: SceneState) -> tuple[np.ndarray, np.ndarray]:
        if ph.update is not None:
            return ph.update(replace(scene, t=self.clock))
        return np.asarray(ph.pos, dtype=float), np.asarray(ph.rot, dtype=float)

    def step(self, scene: SceneState, tcp_pos, tcp_rot, felt_force, speed_scale: float = 1.0) -> Command:
        """Advance by one policy period given what the operator perceives now."""
        c = self.cfg
        if self.finished:
            return self._command(-1, np.zeros(5))
        ph = self.phase
        while ph.skip_if is not None and self.phase_time == 0.0 and ph.skip_if(
                Percept(scene, np.asarray(tcp_pos), np.asarray(tcp_rot), np.asarray(felt_force, dtype=float), 0.0)):
            self._advance()
            if self.finished:
                return self._command(-1, np.zeros(5))
            ph = self.phase
        goal_pos, goal_rot = self.target(ph, scene)
        # tcp: constant-speed approach of the commanded pose towards the goal
        d = goal_pos - self.cmd_pos
        n = np.linalg.norm(d)
        step = ph.speed * speed_scale * c.dt
        self.cmd_pos = goal_pos.copy() if n <= step else self.cmd_pos + d * (step / n)
        w = mat_to_rotvec(goal_rot @ self.cmd_rot.T)
        a = np.linalg.norm(w)
        astep = c.ang_speed * speed_scale * c.dt
        self.cmd_rot = goal_rot.copy() if a <= astep else rotvec_to_mat(w * (astep / a)) @ self.cmd_rot
        # fingers: guarded closing, free opening
        felt = np.asarray(felt_force, dtype=float)
        target = np.asarray(ph.closure, dtype=float)
        touching = felt > c.touch_force
        closing = target > self.closure
        inc = np.where(closing & ~touching, c.close_rate * c.dt, 0.0)
        dec = np.where(~closing, -c.open_rate * c.dt, 0.0)
        self.closure = np.clip(self.closure + inc + dec, 0.0, 1.0)
        self.closure = np.where(closing, np.minimum(self.closure, target), np.maximum(self.closure, target))
        forces = np.where(np.asarray(ph.grip_force) > 0, ph.grip_force, 0.0)
        # completion
        self.phase_time += c.dt
        self.clock += c.dt
        pos_err = np.linalg.norm(goal_pos - np.asarray(tcp_pos))
        rot_err = np.linalg.norm(mat_to_rotvec(goal_rot @ np.asarray(tcp_rot).T))
        hand_settled = np.all(np.abs(self.closure - target) < 1e-6) or np.all(touching | ~closing)
        reached = pos_err < ph.tol and rot_err < c.rot_tol and hand_settled
        if reached and self.reached_time is None:
            self.reached_time = self.phase_time
        cmd = self._command(self.index, forces)
        if self.reached_time is not None and self.phase_time - self.reached_time >= ph.hold_s:
            pct = Percept(scene, np.asarray(tcp_pos), np.asarray(tcp_rot), felt, self.phase_time)
            if ph.done is None or ph.done(pct):
                self._advance()
                return cmd
        if self.phase_time > ph.timeout_s:   # reached or not: a phase never waits forever
            self._advance(f"{ph.name}_timeout")
        return cmd

    def _command(self, idx: int, forces) -> Command:
        return Command(self.cmd_pos.copy(), self.cmd_rot.copy(), closure_to_ctrl(self.hand, self.closure),
                       np.asarray(forces, dtype=float), idx)
