"""Human reaching: movement time by Fitts' law, minimum-jerk profiles with a slow final phase,
signal-dependent endpoint noise and a peak-speed limit.

* Movement time (Shannon form, MacKenzie 1992): ``MT = a + b log2(A / W + 1)`` for amplitude ``A``
  and target width ``W`` (the same law for rotations, amplitude and width in rad), lengthened
  when the profile would exceed the peak hand speed (or peak rotation speed).
* Profile: minimum jerk (Flash & Hogan 1985) in its basic form :func:`min_jerk`; a reach uses
  :class:`ReachProfile`, two quintic segments joined with continuous velocity and acceleration:
  the main phase covers ``1 - slow_phase_distance`` of the amplitude in ``slow_phase_start`` of
  the time, then the slow final phase (Jeannerod 1984) homes in and stops.
* Endpoint noise: isotropic Gaussian with sd ``endpoint_sd_per_width * W_e`` where ``W_e`` is the
  effective width that the movement time buys, ``W_e = A / (2^((MT - a) / b) - 1)`` (so
  ``W_e = W`` at the Fitts time, MacKenzie's ``W_e = 4.133 sd`` convention). For a given
  duration the noise grows with the amplitude: signal-dependent noise (Harris & Wolpert 1998);
  a slower move (speed-limited) is more precise.
* Corrective submovements are planned by the executor (:mod:`.human`) from what the operator
  perceives after a correction latency; each is an ordinary :class:`Submovement`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmark.sim.geometry import mat_to_rotvec, rotvec_to_mat

from .params import OperatorParams


def fitts_time(amplitude: float, width: float, a_ms: float = 12.8, b_ms_per_bit: float = 94.7) -> float:
    """Movement time (s), Shannon form: ``a + b log2(A / W + 1)``; ``A, W`` in the same unit."""
    if width <= 0:
        raise ValueError(f"target width must be > 0, got {width}")
    return 1e-3 * (a_ms + b_ms_per_bit * np.log2(max(float(amplitude), 0.0) / width + 1.0))


def effective_width(amplitude: float, duration: float, a_ms: float, b_ms_per_bit: float) -> float:
    """The target width a movement of this amplitude and duration hits (inverse Fitts)."""
    bits = max((1e3 * duration - a_ms) / b_ms_per_bit, 1e-6)
    return float(amplitude) / (2.0 ** bits - 1.0)


def min_jerk(tau):
    """Minimum-jerk position fraction for normalised time ``tau`` in [0, 1]: 10t^3 - 15t^4 + 6t^5."""
    t = np.clip(tau, 0.0, 1.0)
    return t**3 * (10.0 + t * (-15.0 + 6.0 * t))


def min_jerk_velocity(tau):
    """d/dtau of :func:`min_jerk` (multiply by A / T for m/s)."""
    t = np.clip(tau, 0.0, 1.0)
    return 30.0 * t**2 * (1.0 - t) ** 2


def _quintic(x0, v0, a0, x1, v1, a1, T) -> np.ndarray:
    """Coefficients c0..c5 of the quintic with the given boundary position/velocity/acceleration."""
    A = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4], [6 * T, 12 * T**2, 20 * T**3]])
    b = np.array([x1 - x0 - v0 * T - 0.5 * a0 * T**2, v1 - v0 - a0 * T, a1 - a0])
    c345 = np.linalg.solve(A, b)
    return np.array([x0, v0, 0.5 * a0, *c345])


class ReachProfile:
    """Normalised reach profile s(tau), tau in [0, 1] -> [0, 1], with a slow final phase."""

    def __init__(self, slow_start: float = 0.75, slow_distance: float = 0.1):
        if not (0.0 < slow_start < 1.0 and 0.0 <= slow_distance < 1.0):
            raise ValueError("slow_start must be in (0, 1) and slow_distance in [0, 1)")
        self.ts, self.d = float(slow_start), float(slow_distance)
        if self.d == 0.0:
            self.c1 = self.c2 = None
        else:
            vs = 1.5 * self.d / (1.0 - self.ts)
            self.c1 = _quintic(0.0, 0.0, 0.0, 1.0 - self.d, vs, 0.0, self.ts)
            self.c2 = _quintic(1.0 - self.d, vs, 0.0, 1.0, 0.0, 0.0, 1.0 - self.ts)
            self._d1 = np.polynomial.polynomial.polyder(self.c1)
            self._d2 = np.polynomial.polynomial.polyder(self.c2)
        grid = np.linspace(0.0, 1.0, 2001)
        self.peak_velocity = float(np.max(self.velocity(grid)))
        #: peak |s''(tau)|: a move of amplitude A in T s peaks at this * A / T^2
        self.peak_acceleration = float(np.max(np.abs(np.gradient(self.velocity(grid), grid))))

    def __call__(self, tau):
        if np.isscalar(tau):
            return self._eval(float(tau), 0)
        tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
        if self.c1 is None:
            return min_jerk(tau)
        p1 = np.polynomial.polynomial.polyval(tau, self.c1)
        p2 = np.polynomial.polynomial.polyval(tau - self.ts, self.c2)
        return np.where(tau < self.ts, p1, p2)

    def velocity(self, tau):
        if np.isscalar(tau):
            return self._eval(float(tau), 1)
        tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
        if self.c1 is None:
            return min_jerk_velocity(tau)
        return np.where(tau < self.ts, np.polynomial.polynomial.polyval(tau, self._d1),
                        np.polynomial.polynomial.polyval(tau - self.ts, self._d2))

    def _eval(self, tau: float, order: int) -> float:
        """Scalar fast path (Horner) of the position (order 0) or velocity (order 1)."""
        tau = min(max(tau, 0.0), 1.0)
        if self.c1 is None:
            return float(min_jerk(tau) if order == 0 else min_jerk_velocity(tau))
        if tau < self.ts:
            c, u = (self.c1 if order == 0 else self._d1), tau
        else:
            c, u = (self.c2 if order == 0 else self._d2), tau - self.ts
        acc = 0.0
        for k in range(len(c) - 1, -1, -1):
            acc = acc * u + c[k]
        return acc


@dataclass
class Submovement:
    """One planned move of the hand from (p0, R0) at ``t0`` to (p1, R1) in ``duration`` s."""

    t0: float
    duration: float
    p0: np.ndarray
    p1: np.ndarray
    R0: np.ndarray
    R1: np.ndarray
    profile: ReachProfile
    amplitude: float = 0.0
    kind: str = "primary"

    @property
    def t_end(self) -> float:
        return self.t0 + self.duration

    def _s(self, t: float) -> float:
        return float(self.profile((t - self.t0) / self.duration)) if self.duration > 0 else 1.0

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        s = self._s(t)
        w = mat_to_rotvec(self.R1 @ self.R0.T)
        return self.p0 + s * (self.p1 - self.p0), rotvec_to_mat(s * w) @ self.R0

    def velocity(self, t: float) -> np.ndarray:
        if self.duration <= 0 or not (self.t0 <= t <= self.t_end):
            return np.zeros(3)
        return (self.p1 - self.p0) * float(self.profile.velocity((t - self.t0) / self.duration)) / self.duration

    def acceleration(self, t: float, h: float = 1e-3) -> np.ndarray:
        return (self.velocity(t + h) - self.velocity(t - h)) / (2 * h)

    def angular_velocity(self, t: float) -> np.ndarray:
        """World-frame angular velocity (rad/s) of the planned rotation."""
        if self.duration <= 0 or not (self.t0 <= t <= self.t_end):
            return np.zeros(3)
        w = mat_to_rotvec(self.R1 @ self.R0.T)
        return w * float(self.profile.velocity((t - self.t0) / self.duration)) / self.duration

    def angular_acceleration(self, t: float, h: float = 1e-3) -> np.ndarray:
        return (self.angular_velocity(t + h) - self.angular_velocity(t - h)) / (2 * h)

    def done(self, t: float) -> bool:
        return t >= self.t_end


class MotorSystem:
    """Plans submovements with the operator's motor parameters and noise.

    ``load_inertia``, when set (kinesthetic: the robot arm she moves), maps a 6-D motion
    ``[dp; dtheta]`` to the wrench at her hand that accelerates the load by it per s^2 (the arm's
    operational-space inertia). A move is then no faster than her strength gives the planned peak
    acceleration (``max_hand_force_n``, ``max_hand_torque_nm``): movement time grows with the
    inertia moved (a heavier manipulandum is moved more slowly for the same accuracy), within
    ``reach_effort`` of her strength; without it a fast reach would ask for more than she can
    exert, her wrench would saturate, and the robot hand would lag and then overshoot her hand by
    centimetres (peg seed 6: 30 mm below it, onto the next peg)."""

    def __init__(self, params: OperatorParams, rng: np.random.Generator):
        self.p = params
        self.rng = rng
        self.profile = ReachProfile(params.slow_phase_start, params.slow_phase_distance)
        self.load_inertia = None

    def strength_time(self, dp, dtheta) -> float:
        """Shortest duration (s) whose peak acceleration ``reach_effort`` of her strength gives the
        load (0 without one)."""
        if self.load_inertia is None:
            return 0.0
        w = self.load_inertia(np.concatenate([dp, dtheta]))
        p = self.p
        need = max(float(np.linalg.norm(w[:3])) / p.max_hand_force_n,
                   float(np.linalg.norm(w[3:])) / p.max_hand_torque_nm) / p.reach_effort
        return float(np.sqrt(self.profile.peak_acceleration * need))

    def movement_time(self, amplitude: float, width: float, angle: float = 0.0, rot_width: float = 1.0) -> float:
        p = self.p
        mt = fitts_time(amplitude, width, p.fitts_a_ms, p.fitts_b_ms_per_bit)
        mt = max(mt, fitts_time(angle, rot_width, p.fitts_a_ms, p.fitts_b_ms_per_bit))
        mt = max(mt, self.profile.peak_velocity * amplitude / p.peak_hand_speed,
                 self.profile.peak_velocity * angle / p.peak_wrist_speed)
        return max(mt, 1e-3 * p.min_movement_ms)

    def plan(self, t0: float, p_now, R_now, p_goal, R_goal, width: float, rot_width: float,
             kind: str = "primary", mean_speed: float | None = None) -> Submovement:
        """A move from the hand's pose now towards an intended goal (both in the hand's own
        space), with endpoint noise: the hand ends near, not at, the goal. ``mean_speed``: an
        upper bound on the average speed (careful transport of a held object)."""
        p = self.p
        p_now, p_goal = np.asarray(p_now, dtype=float), np.asarray(p_goal, dtype=float)
        R_now, R_goal = np.asarray(R_now, dtype=float), np.asarray(R_goal, dtype=float)
        A = float(np.linalg.norm(p_goal - p_now))
        w = mat_to_rotvec(R_goal @ R_now.T)
        theta = float(np.linalg.norm(w))
        T = max(self.movement_time(A, width, theta, rot_width), self.strength_time(p_goal - p_now, w))
        if mean_speed is not None and mean_speed > 0:
            T = max(T, A / mean_speed)
        sd = p.endpoint_sd_per_width * effective_width(A, T, p.fitts_a_ms, p.fitts_b_ms_per_bit)
        sd_rot = p.endpoint_sd_per_width * effective_width(theta, T, p.fitts_a_ms, p.fitts_b_ms_per_bit)
        p_end = p_goal + self.rng.normal(0.0, sd, 3)
        R_end = rotvec_to_mat(self.rng.normal(0.0, sd_rot, 3)) @ R_goal
        return Submovement(t0, T, p_now.copy(), p_end, R_now.copy(), R_end, self.profile, A, kind)


__all__ = ["MotorSystem", "ReachProfile", "Submovement", "effective_width", "fitts_time", "min_jerk",
           "min_jerk_velocity"]
