"""How the simulated operator closes the hand and sets the grip force.

Both strategies output a per-finger *closure* (5,), thumb first, in the units of the task skill's
synergy (0 = the hand's open posture, 1 = the pinch where the pads meet at the grasp centre);
closures above 1 are a flexion past the pinch posture (pressing). The collectors turn closures
into robot targets: straps pulling the passive robot fingers (kinesthetic), or human finger poses
that are tracked and retargeted (teleop). No force is ever commanded: the force on an object is
what the straps' stiffness, or the servo stiffness of the retargeted hand, makes of the finger
flexion the object resists.

* :class:`ClosedLoopGrip` (kinesthetic, touch intact; teleop with a haptic glove): closes at the
  human closing speed, slowing into the planned closure (``finger_approach_tau_ms``), until
  contact is felt, then adjusts the flexion on the felt normal force — delayed by the reflex
  latency (74 ms, Johansson & Westling 1987; with a glove plus its latency), with a loop time
  constant of the loading phase and a learnt estimate of the finger's force per flexion — towards
  the skill's grip force, raised to ``grip_safety_margin`` x the felt slip force (load / friction)
  when the load demands it (Westling & Johansson 1984): all digits together, by one factor, so
  that the grasp's total normal force stays the margin above its pads' total shear over friction
  (the object's weight once lifted, a turned cap's torque over the lever arm); a raised grip stays
  raised until the grip ends (the slip-triggered increase sets a new grip-to-load ratio, Johansson
  & Westling 1987). A finger flexed past its planned closure whose felt force no longer grows as
  it flexes on, its pad sliding, is dragging the object, not pressing it: it stops flexing further
  (``flex_stall_*``) and counts as settled. A force within the force JND of the target counts as
  reached.
* :class:`OpenLoopGrip` (VR teleop, no haptics): closes along a minimum-jerk profile towards the
  skill's closure; a contact is known only when it is *seen* (through the delayed video), and the
  finger stops a visual reaction time later (190 ms): it keeps closing meanwhile. The operator
  then squeezes open loop: without touch people grip with ≈2.3x the force they use with it
  (Heijnsdijk et al. 2004; Wagner & Howe 2007). Squeezing with force F flexes a human fingertip
  by F / k_h (k_h: fingertip stiffness of an active pinch, ``human_finger_stiffness_n_per_mm``);
  the VR operator, closing on air, makes the posture she would make squeezing a real object with
  2.3x the skill's grip force, i.e. an *extra flexion* after the seen contact of
  ``dx = open_loop_grip_factor * grip_force / k_h`` of fingertip travel (e.g. 2.3 * 3 N / 0.5 N/mm
  = 13.8 mm), converted to closure with the fingertip travel per unit closure. The retargeted robot
  finger is position-servoed to that posture; its servo stiffness and the object turn the flexion
  into force (with the Inspire servo at ~0.5 N/mm at the pad, about the same ratio; more where the
  finger kept closing during the latency, less where the object yields). Then, with
  ``move_and_wait``, she waits one loop delay to see the result.
"""

from __future__ import annotations

import numpy as np

from .motor import min_jerk
from .params import OperatorParams

EPS = 1e-3
SETTLE = 0.005      # closure units: close enough to the planned closure to count as there


class ClosedLoopGrip:
    """Closed loop on felt force (kinesthetic; teleop with a haptic glove).

    In contact, the flexion rate is ``(F* - F_felt) / (K_est * tau)``: ``tau`` the force-loop
    time constant, ``K_est`` the operator's estimate of the force gained per unit of flexion,
    learnt from what is felt (the felt force change over the flexion made one reflex latency
    earlier, since contact), starting from ``grip_stiffness_prior_n``; the rate never exceeds the
    free closing speed. The four fingers pressing together share one drive (their mean rate;
    settled on their mean force): independent loops on fingers coupled through the object would
    push it back and forth between them. The thumb and the fingers opposite it squeeze one object:
    held between them it is free to move, so both sides feel the same squeeze, and a flexion of
    either side raises it for both. Each side then makes half of the correction: two loops that
    each made all of it would double the loop gain, and with the reflex latency the grip rings
    (peg, seed 1: the thumb's force swung 1.8-7.8 N at ~3 Hz around its 4 N target, and the peg
    was lifted on a trough)."""

    def __init__(self, params: OperatorParams, friction: float = 1.0, c_max: float = 2.5, lag_s: float | None = None):
        """``lag_s``: seconds from a finger flexion to feeling its force, the flexion the felt force
        answers to (default: the reflex latency, the strapped hand of the kinesthetic teacher; with
        a haptic glove also the command path and the glove's latency)."""
        self.p = params
        self.lag = 1e-3 * params.reflex_latency_ms if lag_s is None else float(lag_s)
        self.mu = float(friction)
        self.c_max = c_max
        self.reset()

    def reset(self, c0=None) -> None:
        self.c = np.zeros(5) if c0 is None else np.asarray(c0, dtype=float).copy()
        self.force_target = np.zeros(5)
        self._settled = np.ones(5, dtype=bool)
        self._hist: list[tuple[float, np.ndarray]] = []
        self._contact = np.zeros(5, dtype=bool)
        self._c_on = np.zeros(5)
        self._f_on = np.zeros(5)
        self.k_est = np.full(5, self.p.grip_stiffness_prior_n)
        self._established = np.zeros(5, dtype=bool)     # reached its force once, still touching
        self._c_anchor = np.full(5, np.nan)
        self._f_anchor = np.zeros(5)
        self.stalled = np.zeros(5, dtype=bool)
        self._f_hold = np.zeros(5)

    def _closure_at(self, t: float) -> np.ndarray:
        """The closure one loop lag (``lag_s``) ago: the flexion the felt force answers to."""
        lag = self.lag
        for ts, c in reversed(self._hist):
            if ts <= t - lag + 1e-9:
                return c
        return self._hist[0][1] if self._hist else self.c

    def _grip_target(self, grip: np.ndarray, shear: np.ndarray) -> np.ndarray:
        """The force targets (5,) for the skill's grip forces ``grip`` (5,) under the felt load.
        The grasp holds while the total shear at its established pads (the object's weight once
        lifted, a turned cap's torque over the pads' lever arm; a shear present when the grip was
        established counts too: a pad slips when its shear reaches friction x normal, whatever
        its origin) stays within friction x their total normal force; the operator keeps it
        ``grip_safety_margin`` inside (Westling & Johansson 1984) by raising every digit's force
        by one factor (the digits' normal forces balance through the object: raising one digit
        alone pushes the object off the others), and keeps a raised force until the digit's grip
        ends (Johansson & Westling 1987: the slip-triggered increase sets a new grip-to-load
        ratio). A later, larger grip of the skill (pressing a plunger) is not raised by a factor
        learnt on the smaller one."""
        established = self._established & (grip > 0)
        need = 1.0
        if established.any():
            need = max(need, self.p.grip_safety_margin * float(shear[established].sum()) / (
                self.mu * float(grip[established].sum())))
        f_star = grip * need
        self._f_hold = np.where(grip > 0, np.maximum(self._f_hold, f_star), 0.0)
        return np.maximum(f_star, self._f_hold)

    def _stall(self, i: int, c_then: float, f: float, shear: float, rate: float, planned: float) -> float:
        """Finger ``i``'s flexion rate, held at zero while, flexed past its planned closure,
        pressing on no longer raises the felt force and the pad slides: every ``flex_stall_window``
        of further flexion (as felt, one latency late) the force gained is compared with
        ``flex_stall_gain_n`` per unit closure, and the felt shear with the slip limit (friction x
        normal / ``grip_safety_margin``). A finger that slides over a round part (a thumb curling
        under a cap's rim) presses no harder for its flexion; flexing on would only drag the part.
        (A soft part also gives little force per flexion, but without the slide; and within the
        planned closure a light grasp is still closing.) Easing off (a negative rate) clears the
        stall."""
        p = self.p
        if c_then < planned + p.flex_stall_window:
            self._c_anchor[i], self.stalled[i] = np.nan, False
            return rate
        if np.isnan(self._c_anchor[i]) or c_then < self._c_anchor[i] - 1e-9:
            self._c_anchor[i], self._f_anchor[i] = c_then, f
        elif c_then - self._c_anchor[i] >= p.flex_stall_window:
            gain = (f - self._f_anchor[i]) / (c_then - self._c_anchor[i])
            sliding = shear >= self.mu * f / p.grip_safety_margin
            self.stalled[i] = gain < p.flex_stall_gain_n and sliding
            self._c_anchor[i], self._f_anchor[i] = c_then, f
        if rate < 0:
            self.stalled[i] = False
        return 0.0 if self.stalled[i] and rate > 0 else rate

    def step(self, t: float, dt: float, target, grip_force, normal, shear, pushing: bool = False) -> np.ndarray:
        """Advance by ``dt`` with the skill's closure and grip-force targets and the felt (already
        delayed) normal and shear forces, all (5,). Returns the closure (5,). ``pushing``: the held
        part is being pushed against a resistance; a felt force above the target is then the push
        coming through the part, and the fingers do not ease off (grip force rises with the load
        force, Flanagan & Wing 1993; opening the thumb would let the part turn out of the hand)."""
        p = self.p
        rate = 1.0 / p.finger_close_time_s
        tau = 1e-3 * p.grip_force_time_constant_ms
        slow = 1e-3 * p.finger_approach_tau_ms
        target = np.asarray(target, dtype=float)
        grip = np.asarray(grip_force, dtype=float)
        normal = np.asarray(normal, dtype=float)
        touching = normal > p.touch_force_n
        shear = np.asarray(shear, dtype=float)
        f_star = self._grip_target(grip, shear)
        self.force_target = np.where(grip > 0, f_star, 0.0)
        c_then = self._closure_at(t)
        settled = np.zeros(5, dtype=bool)
        # once a finger has touched the object it stays on the felt-force loop for as long as the
        # phase grips: a touch that fades for a moment is felt as too little force (and answered
        # at the loop's rate), not as an object not yet reached (answered by closing at the
        # search speed, which on a fragile object overshoots by the speed times the latency)
        self._contact &= grip > 0
        force_mode = (grip > 0) & (touching | self._contact)
        rates = np.zeros(5)
        for i in np.flatnonzero(force_mode):
            if not self._contact[i]:
                self._contact[i], self._c_on[i], self._f_on[i] = True, c_then[i], normal[i]
            dc_felt = c_then[i] - self._c_on[i]
            if dc_felt > 0.05:          # refine slowly from what is felt
                k_meas = (normal[i] - self._f_on[i]) / dc_felt
                k_meas = float(np.clip(k_meas, 0.5 * p.grip_stiffness_prior_n,
                                       p.grip_stiffness_range * p.grip_stiffness_prior_n))
                self.k_est[i] += p.grip_stiffness_learn_rate * (k_meas - self.k_est[i])
            rates[i] = float(np.clip((f_star[i] - normal[i]) / (self.k_est[i] * tau), 0.0 if pushing else -rate, rate))
            rates[i] = self._stall(i, c_then[i], normal[i], shear[i], rates[i], target[i])
        # the four fingers flex under one drive (the right hand's; the thumb is the left hand's):
        # fingers pressing on the same object share the mean flexion rate instead of fighting
        group = force_mode & (np.arange(5) > 0)
        if group.sum() > 1:
            rates[group] = rates[group].mean()
        if force_mode[0] and group.any():   # thumb against fingers: one squeeze, half the correction each
            rates[0] *= 0.5
            rates[group] *= 0.5
        for i in range(5):
            c = self.c[i]
            if force_mode[i]:
                c = min(c + rates[i] * dt, self.c_max)
                # reached, or as much as pressing gives: a stalled finger is done
                settled[i] = normal[i] >= (1.0 - p.force_jnd) * f_star[i] or self.stalled[i]
                self._established[i] |= settled[i]
            else:
                if not touching[i]:
                    self._contact[i] = False
                    self._established[i] = False
                self._c_anchor[i], self.stalled[i] = np.nan, False
                if target[i] > c + EPS or (grip[i] > 0 and c < self.c_max):
                    # closing (guarded): stop at the first felt contact; with a grip target keep
                    # searching past the planned closure until something is felt
                    if touching[i]:
                        settled[i] = True
                    else:
                        searching = grip[i] > 0 and c >= target[i] - SETTLE
                        limit = self.c_max if searching else target[i]
                        # free closing slows into the planned closure (searching past it: slowly)
                        v = rate if searching else min(rate, (target[i] - c) / slow + 0.05)
                        if searching:
                            v = min(rate, 0.1 / slow)
                        c = min(c + v * dt, limit)
                        if not searching and target[i] - c < SETTLE:
                            c = target[i]
                        settled[i] = grip[i] <= 0 and c >= target[i] - EPS
                else:
                    c = max(c - rate * dt, target[i])
                    settled[i] = c <= target[i] + EPS
            self.c[i] = max(c, 0.0)
        if group.sum() > 1:                 # the group is settled when its mean force is reached
            ok = np.mean(normal[group]) >= (1.0 - p.force_jnd) * np.mean(f_star[group])
            settled[group] = ok or bool(np.all(settled[group]))
        self._settled = settled
        self._hist.append((t, self.c.copy()))
        if len(self._hist) > 64:
            del self._hist[:16]
        return self.c.copy()

    def settled(self) -> np.ndarray:
        return self._settled.copy()

    def touch_closure(self) -> np.ndarray:
        """(5,) the closure at which each finger touching the part now first felt it (NaN for a
        finger not touching): where a ``Phase.meta["relax"]`` phase eases it back to."""
        return np.where(self._contact, self._c_on, np.nan)

    def tighten(self) -> None:
        """A slip seen: raise the held grip by the safety margin (a slip-triggered increase)."""
        self._f_hold = np.maximum(self._f_hold, self.force_target) * self.p.grip_safety_margin

    def ease(self) -> None:
        """A dent seen: drop any raised grip back to the skill's (with the load's need)."""
        self._f_hold = np.zeros(5)

    def activity(self) -> str:
        """"grasping" while any finger is still closing or adjusting its force, else ""."""
        return "" if self._settled.all() else "grasping"


class OpenLoopGrip:
    """Close until contact is seen, then squeeze open loop (VR teleop)."""

    def __init__(self, params: OperatorParams, tip_travel, loop_delay: float, c_max: float = 2.0):
        """``tip_travel`` (5,): fingertip travel (m) per unit closure; ``loop_delay`` (s): from a
        finger motion to seeing it (command path + video)."""
        self.p = params
        self.tip_travel = np.maximum(np.asarray(tip_travel, dtype=float), 1e-3)
        self.loop_delay = float(loop_delay)
        self.c_max = c_max
        self.c = np.zeros(5)
        self._seg = [None] * 5           # (t0, T, c0, c1)
        self._target = np.full(5, np.nan)
        self._grip = np.zeros(5)
        self._stage = ["idle"] * 5       # idle | closing | reacting | squeezing | waiting | holding | opening
        self._t_mark = np.zeros(5)
        self._squeezed = np.zeros(5, dtype=bool)
        self._c_touch = np.zeros(5)       # the closure where each squeezed finger was seen to touch
        self._settled = np.ones(5, dtype=bool)

    def reset(self, c0=None) -> None:
        self.__init__(self.p, self.tip_travel, self.loop_delay, self.c_max)
        if c0 is not None:
            self.c = np.asarray(c0, dtype=float).copy()

    def overgrip_closure(self, grip_force) -> np.ndarray:
        """Extra closure squeezed in after a seen contact for grip-force targets (5,) N."""
        dx = self.p.open_loop_grip_factor * np.asarray(grip_force, dtype=float) / (
            1e3 * self.p.human_finger_stiffness_n_per_mm)
        return dx / self.tip_travel

    def _move(self, i: int, t: float, c1: float, T: float | None = None) -> None:
        c0 = self.c[i]
        if T is None:
            T = max(self.p.finger_close_time_s * abs(c1 - c0), 0.1)
        self._seg[i] = (t, T, c0, c1)

    def _pos(self, i: int, t: float) -> float:
        seg = self._seg[i]
        if seg is None:
            return self.c[i]
        t0, T, c0, c1 = seg
        return float(c0 + (c1 - c0) * min_jerk((t - t0) / T))

    def _seg_done(self, i: int, t: float) -> bool:
        seg = self._seg[i]
        return seg is None or t >= seg[0] + seg[1]

    def step(self, t: float, dt: float, target, grip_force, seen_normal) -> np.ndarray:
        """Advance to time ``t`` with the skill's closure and grip-force targets and the normal
        forces seen in the (delayed) video, all (5,). Returns the closure (5,)."""
        p = self.p
        self._now = t
        target = np.asarray(target, dtype=float)
        grip = np.asarray(grip_force, dtype=float)
        seen = np.asarray(seen_normal, dtype=float) > p.touch_force_n
        wait = self.loop_delay if p.move_and_wait else 0.0
        for i in range(5):
            if not (abs(target[i] - self._target[i]) < EPS and (grip[i] > 0) == (self._grip[i] > 0)):
                carried = self._stage[i] in ("squeezing", "waiting", "holding") and self._squeezed[i] and grip[i] > 0
                self._target[i], self._grip[i] = target[i], grip[i]
                if not carried:                       # (a grasp carried into the next phase stays)
                    self._squeezed[i] = False
                    if seen[i] and (target[i] > self.c[i] + EPS or grip[i] > 0):
                        # a finger already seen touching is not closed further (a guarded close
                        # stops at a contact, as the felt one does); asked to grip, she squeezes
                        # from where it touches, without waiting to see the contact again
                        if grip[i] > 0:
                            self._squeezed[i] = True
                            self._c_touch[i] = self.c[i]
                            self._stage[i] = "squeezing"
                            self._move(i, t, min(self.c[i] + self.overgrip_closure(grip)[i], self.c_max),
                                       p.squeeze_time_s)
                        else:
                            self._seg[i] = None
                            self._stage[i] = "holding"
                    elif abs(target[i] - self.c[i]) > EPS:
                        self._stage[i] = "closing" if target[i] > self.c[i] else "opening"
                        self._move(i, t, target[i])
                    else:
                        self._stage[i] = "holding"
            st = self._stage[i]
            if st in ("closing", "waiting", "holding") and seen[i] and not self._squeezed[i] \
                    and target[i] > EPS and (st == "closing" or grip[i] > 0):
                self._stage[i], self._t_mark[i] = "reacting", t + 1e-3 * p.visual_reaction_ms
            elif st == "closing" and self._seg_done(i, t):
                self._stage[i], self._t_mark[i] = "waiting", t + wait      # look again after a loop delay
            elif st == "reacting" and t >= self._t_mark[i]:
                self.c[i] = self._pos(i, t)
                self._squeezed[i] = True
                self._c_touch[i] = self.c[i]
                if grip[i] > 0:
                    self._stage[i] = "squeezing"
                    self._move(i, t, min(self.c[i] + self.overgrip_closure(grip)[i], self.c_max), p.squeeze_time_s)
                else:
                    self._seg[i] = None
                    self._stage[i], self._t_mark[i] = "waiting", t + wait
            elif st == "squeezing" and self._seg_done(i, t):
                self._stage[i], self._t_mark[i] = "waiting", t + wait
            elif st == "waiting" and t >= self._t_mark[i]:
                self._stage[i] = "holding"
            elif st == "opening" and self._seg_done(i, t):
                self._stage[i] = "holding"
            self.c[i] = self._pos(i, t)
            self._settled[i] = self._stage[i] == "holding"
        return self.c.copy()

    def settled(self) -> np.ndarray:
        return self._settled.copy()

    def touch_closure(self) -> np.ndarray:
        """(5,) the closure at which each squeezing finger was seen to touch the part (NaN for
        one that squeezes nothing): where a ``Phase.meta["relax"]`` phase eases it back to."""
        return np.where(self._squeezed, self._c_touch, np.nan)

    def tighten(self) -> None:
        """A slip seen: squeeze the gripping fingers once more by the open-loop squeeze."""
        self._resqueeze(1.0)

    def ease(self) -> None:
        """A dent seen: open the gripping fingers by half the open-loop squeeze [EST: she eases
        off until the wall looks round again, without seeing the force]."""
        self._resqueeze(-0.5)

    def _resqueeze(self, k: float) -> None:
        for i in np.flatnonzero(self._squeezed & (self._grip > 0)):
            c1 = float(np.clip(self.c[i] + k * self.overgrip_closure(self._grip)[i], 0.0, self.c_max))
            self._seg[i] = (self._now, self.p.squeeze_time_s, self.c[i], c1)
            self._stage[i] = "squeezing"

    _now = 0.0

    def activity(self) -> str:
        """"grasping" while any finger moves (closing, reacting to a seen contact, squeezing,
        opening); else "waiting" while any waits one loop delay to see its result; else ""."""
        if any(st in self.MOVING for st in self._stage):
            return "grasping"
        return "waiting" if "waiting" in self._stage else ""

    MOVING = ("closing", "reacting", "squeezing", "opening")


__all__ = ["ClosedLoopGrip", "OpenLoopGrip"]
