"""The simulated person: executes a task's :class:`~benchmark.tasks.Skill` like a human.

Every control tick (100 Hz) :meth:`HumanOperator.tick` takes what the operator's senses report and
returns where the operator's hand is (the tcp pose the hand means, in world coordinates), its
planned velocity and acceleration, and the finger closures. The collectors turn that into robot
motion through their interface (spring-coupled kinesthetic guiding, or tracked VR teleoperation).

Behaviour, phase by phase:

* The skill is planned from the *seen* scene (pose errors, delayed video), when the operator first
  looks and again on every retry.
* Reaching: at each look the operator compares the phase target with where the robot hand is seen;
  outside the phase tolerance (orientation: ``rot_tol_deg``) a submovement (Fitts time, minimum-jerk
  profile with a slow final phase, endpoint noise; :mod:`.motor`) moves the operator's own hand by
  the seen error. Free moves go as fast as human limits allow; with an object held, or towards a
  a goal that brings the hand from afar to within ``near_object_mm`` of a seen object, the
  average speed stays within the phase's ``speed`` (the task's careful transport and approach). The end of a move is
  judged once the seen hand has stopped (``settle_speed``). The next look comes one
  visual-correction latency (110 ms) after the move ends, plus, with ``move_and_wait``, one loop
  delay (command path + video) for the video to show the result (Ferrell 1965). Inside the
  tolerance the operator holds and keeps looking.
* Fingers: the grip strategy of the interface (:mod:`.grip`) runs every tick.
* A phase is reached when on target with the hand settled; after its ``hold_s`` its ``done``
  predicate (on the seen scene and the felt, or seen, fingertip forces) ends it. A phase that runs
  past its ``timeout_s`` is abandoned, as the skill contract says (recorded).
* Retries: when a held object is lost (no gripping finger in contact, noticed after the reflex
  latency when felt, a visual reaction time when seen), or when the task does not look done
  ``outcome_wait_s`` after the last phase, the operator looks again, re-plans the skill from the
  seen scene and starts over (re-approach), up to ``max_retries`` times; after ``give_up_s`` of
  demonstration time, or past the retry bound, the operator gives up.
* Time: every tick is charged to one activity (moving, correcting, waiting, stopped, grasping,
  holding; :mod:`.timing`); :meth:`HumanOperator.info` reports the seconds per activity for the
  episode and per phase.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from benchmark.sim.geometry import mat_to_rotvec, rotvec_to_mat
from benchmark.tasks import Percept, Phase

from .motor import MotorSystem, Submovement
from .params import OperatorParams
from .perception import HAND_KEY, Seen, Senses
from .timing import TimeLedger, classify, phase_time, time_by_activity


@dataclass
class HumanCommand:
    """The operator's hand this tick: intended tcp pose (world), planned velocity and acceleration
    (m/s, m/s^2), finger closures (5,), the phase index (-1 before the plan / after the skill),
    planned angular velocity and acceleration (world, rad/s, rad/s^2)."""

    pos: np.ndarray
    rot: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    closure: np.ndarray
    phase: int
    angvel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angacc: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class PhaseLog:
    name: str
    t_start: float
    t_end: float | None = None
    outcome: str = ""           # done | timeout | skipped | retry:<reason>


@dataclass
class HumanState:
    retries: int = 0
    retry_reasons: list[str] = field(default_factory=list)
    phases: list[PhaseLog] = field(default_factory=list)
    submovements: int = 0
    corrective: int = 0
    stops: int = 0
    gave_up: str = ""
    seen_reactions: list[str] = field(default_factory=list)


class HumanOperator:
    """See the module docstring. ``grip`` is a :class:`~.grip.ClosedLoopGrip` (with senses that
    feel touch, ``senses.haptic``: kinesthetic, or teleop with a haptic glove) or an
    :class:`~.grip.OpenLoopGrip`. ``coupled``: the operator's hand is coupled to the robot hand
    (kinesthetic, hand over hand), so it never runs further ahead of the robot hand than she would
    push a resisting one (``max_push_past_*``); a tracked hand (teleop, glove or not) is free."""

    def __init__(self, params: OperatorParams, rng: np.random.Generator, task, hand, senses: Senses, grip,
                 tcp_pos, tcp_rot, t0: float = 0.0, coupled: bool = False):
        self.p = params
        self.coupled = bool(coupled)
        self.rng = rng
        self.task, self.hand = task, hand
        self.senses = senses
        self.grip = grip
        self.motor = MotorSystem(params, rng)
        self.h_pos = np.asarray(tcp_pos, dtype=float).copy()
        self.h_rot = np.asarray(tcp_rot, dtype=float).copy()
        self.sub: Submovement | None = None
        self.skill = None
        self.index = 0
        self.t0 = t0
        self.next_look = t0 + 1e-3 * params.visual_correction_ms
        self.phase_start = t0
        self.reached_at: float | None = None
        self.on_target = False
        self.held = False
        self.letting_go = False
        self.lost_since: float | None = None
        self.finished_at: float | None = None
        self.state = HumanState()
        self._closure_target = np.zeros(5)
        self._grip_target = np.zeros(5)
        self._c = np.zeros(5)
        self.rot_tol = np.radians(params.rot_tol_deg)
        self.ledger = TimeLedger()

    # ------------------------------------------------------------------ status
    @property
    def gave_up(self) -> bool:
        return bool(self.state.gave_up)

    @property
    def finished(self) -> bool:
        return self.skill is not None and self.index >= len(self.skill)

    @property
    def phase(self) -> Phase | None:
        if self.skill is None or self.finished:
            return None
        return self.skill.phases[self.index]

    def info(self, t_end: float | None = None) -> dict:
        """The episode's counts, phase log and where its time went, up to ``t_end`` (s, the
        episode's duration; default: the end of the last tick)."""
        s = self.state
        t_end = self.ledger.end() if t_end is None else float(t_end)
        done = sum(1 for ph in s.phases if ph.outcome == "done")
        return {"retries": s.retries, "retry_reasons": list(s.retry_reasons), "phases_completed": done,
                "phase_log": [[ph.name, round(ph.t_start, 3), None if ph.t_end is None else round(ph.t_end, 3),
                               ph.outcome] for ph in s.phases],
                "submovements": s.submovements, "corrective_submovements": s.corrective,
                "collision_stops": s.stops, "seen_reactions": list(s.seen_reactions),
                "gave_up": s.gave_up,
                "time_by_activity": time_by_activity(self.ledger, [ph.outcome for ph in s.phases], t_end),
                "phase_time": phase_time(self.ledger, s.phases, t_end)}

    # ------------------------------------------------------------------ phases
    def _percept(self, seen: Seen, force, t: float) -> Percept:
        return Percept(seen.scene, seen.tcp_pos, seen.tcp_rot, np.asarray(force, dtype=float), t - self.phase_start)

    def _start_phase(self, t: float, seen: Seen, force) -> None:
        while not self.finished:
            ph = self.phase
            if ph.skip_if is not None and ph.skip_if(Percept(seen.scene, seen.tcp_pos, seen.tcp_rot,
                                                             np.asarray(force, dtype=float), 0.0)):
                self.state.phases.append(PhaseLog(ph.name, t, t, "skipped"))
                self.index += 1
                continue
            self.state.phases.append(PhaseLog(ph.name, t))
            self._closure_target = np.asarray(ph.closure, dtype=float)
            self._grip_target = np.asarray(ph.grip_force, dtype=float)
            if ph.meta.get("relax"):
                # letting go without opening: a finger that squeezed the part stays where it
                # touched it and presses no more (the strap or the position servo of a finger
                # left at its squeezed closure would push the freed part sideways)
                self._closure_target = np.fmin(self._closure_target, self.grip.touch_closure())  # NaN: no touch
            # opening the hand off what it held: the fingers touch it until they are off
            self.letting_go = self.held and not np.any(self._grip_target > 0)
            if not np.any(self._grip_target > 0):
                self.held = False
            break
        self.phase_start = t
        self.reached_at = None
        self.on_target = False
        self.lost_since = None
        if self.sub is None or self.sub.done(t):
            self.next_look = t
        if self.finished:
            self.finished_at = t

    def _end_phase(self, t: float, outcome: str) -> None:
        log = self.state.phases[-1]
        log.t_end, log.outcome = t, outcome
        if outcome == "done" and np.any(self._grip_target > 0):
            self.held = True
        self.index += 1

    def stop(self, t: float, pos, rot, against=None) -> None:
        """Unexpected resistance felt: stop pushing — the hand stays where the robot hand at ``pos``,
        ``rot`` is — and look again after a visual-correction latency (a new submovement, with new
        noise). ``against`` (3,), when given: the direction she was pushing into the resistance (the
        opposite of the force it puts on the hand). Only her lead along it is taken back; across it
        her hand stays where it is: coupled to an arm that her hand holds a few millimetres off
        (overshoot, sag), putting her whole hand on the robot hand's pose would let the arm sink by
        that offset at every stop (kinesthetic cup, Inspire, seed 12: a collision in ``slide_in``
        left the hand 5 mm below its target; the thumb dragged on the table and the cup buckled)."""
        if t < self._stop_until:
            return
        pos = np.asarray(pos, dtype=float)
        n = None if against is None else np.asarray(against, dtype=float)
        if n is not None and np.linalg.norm(n) > 0:
            n = n / np.linalg.norm(n)
            hp = self.hand_pose(t)[0]
            pos = hp - max(float((hp - pos) @ n), 0.0) * n
        self.sub = None
        self.h_pos, self.h_rot = pos.copy(), np.asarray(rot, dtype=float).copy()
        self.next_look = t + 1e-3 * self.p.visual_correction_ms
        self._stop_until = self.next_look
        self.state.stops += 1

    @property
    def expects_contact(self) -> bool:
        """Contact is meant: holding an object, closing on it with a grip-force target, closing the
        fingers onto the object to grasp (``Phase.meta["touch"]``: the guarded closing steps) or
        opening them off the object just held (the fingers touch it until they are off)."""
        ph = self.phase
        return (self.held or ph is None or bool(np.any(np.asarray(ph.grip_force) > 0))
                or bool(ph.meta.get("touch")) or self.letting_go)

    _stop_until = -1.0

    def retry(self, t: float, reason: str) -> None:
        """Start over: look again, re-plan from the seen scene, re-approach."""
        if self.state.phases and self.state.phases[-1].t_end is None:
            self.state.phases[-1].t_end, self.state.phases[-1].outcome = t, f"retry:{reason}"
        self.state.retries += 1
        self.state.retry_reasons.append(reason)
        if self.state.retries > self.p.max_retries:
            self.state.gave_up = f"retries_exhausted:{reason}"
            return
        self.senses.view.new_look()
        self.skill = None
        self.index = 0
        self.held = False
        self.letting_go = False
        self.finished_at = None
        # her hand stays where it is now while she looks again (not where it last stopped)
        pos, rot = self.hand_pose(t)
        self.h_pos, self.h_rot = np.array(pos, dtype=float), np.array(rot, dtype=float)
        self.sub = None
        self.next_look = t + 1e-3 * self.p.visual_reaction_ms

    # ------------------------------------------------------------------ the loop
    def _latency(self) -> float:
        return 1e-3 * self.p.visual_correction_ms + (self.senses.loop_delay if self.p.move_and_wait else 0.0)

    def _target(self, ph: Phase, seen: Seen) -> tuple[np.ndarray, np.ndarray]:
        if ph.update is not None:
            pos, rot = ph.update(replace(seen.scene, t=seen.t_state))
        else:
            pos, rot = ph.pos, ph.rot
        return np.asarray(pos, dtype=float), np.asarray(rot, dtype=float)

    def _look(self, t: float, seen: Seen) -> None:
        ph = self.phase
        # holding still: judge the hand from everything seen since it stopped
        since = t - (self.sub.t_end if self.sub is not None else self.t0)
        lo, hi = 1e-3 * self.p.visual_integration_ms, 1e-3 * self.p.visual_hold_integration_ms
        if since > lo:
            seen = self.senses.seen(t, min(max(since, lo), hi))
        # judge the end of a movement once the hand has stopped, waiting at most a visual reaction
        # time for it (a hand that jitters, e.g. under tracking noise, is judged where it is)
        if seen.tcp_speed > self.p.settle_speed:
            if self._settle_deadline is None:
                self._settle_deadline = t + 1e-3 * self.p.visual_reaction_ms
            if t < self._settle_deadline:
                self.next_look = t + 0.02
                return
        self._settle_deadline = None
        pos, rot = self._target(ph, seen)
        e = pos - seen.tcp_pos
        er = mat_to_rotvec(rot @ np.asarray(seen.tcp_rot).T)
        if np.linalg.norm(e) < ph.tol and np.linalg.norm(er) < self.rot_tol:
            self.on_target = True
            self.next_look = t + 1e-3 * self.p.visual_correction_ms
            return
        self.on_target = False
        hp, hr = self.hand_pose(t)
        kind = "primary" if self.reached_at is None and not self._moved_in_phase else "corrective"
        # the goal: the hand moved by the seen error. Coupled to the robot hand (kinesthetic), the
        # operator's hand is never further ahead of it than she would push a resisting robot hand
        # (no wind-up of corrections against a blocked hand)
        if self.coupled:
            ahead = hp - seen.tcp_pos
            lim = self._push_limit(ph)
            if np.linalg.norm(ahead) > lim:
                hp = seen.tcp_pos + ahead * (lim / np.linalg.norm(ahead))
            w = mat_to_rotvec(hr @ np.asarray(seen.tcp_rot).T)
            lim_r = np.radians(self.p.max_push_past_deg)
            if np.linalg.norm(w) > lim_r:
                hr = rotvec_to_mat(w * (lim_r / np.linalg.norm(w))) @ np.asarray(seen.tcp_rot)
        goal, goal_rot = self._light_press(ph, hp + e, seen.tcp_pos), rotvec_to_mat(er) @ hr
        # with an object in hand the operator keeps to the task's transport speed (careful carrying
        # is part of the task instruction), and so does a free move that ends near an object (the
        # hand slows as it nears what it will touch); other free moves only to the human limits
        care = ph.speed if (self.held or self._near_object(goal, seen)) and ph.speed > 0 else None
        self.sub = self.motor.plan(t, *self.hand_pose(t), goal, goal_rot, 2 * ph.tol, 2 * self.rot_tol, kind,
                                   mean_speed=care)
        self._moved_in_phase = True
        self.state.submovements += 1
        self.state.corrective += kind == "corrective"
        self.next_look = self.sub.t_end + self._latency()

    def _push_limit(self, ph: Phase) -> float:
        """How far (m) her corrections may take her hand ahead of the coupled robot hand: where she
        pushes a held part in (``Phase.meta["press"]``, not a search) as far as ``press_force_n``
        takes it through her hand's stiffness, elsewhere ``max_push_past_mm`` (no wind-up against a
        blocked hand). With the 20 mm (10 N) limit everywhere, a charger whose two prongs take
        10 N stopped halfway in (kinesthetic XHand seed 9: 10 mm deep after the insert's 8 s, then
        dropped)."""
        lim = 1e-3 * self.p.max_push_past_mm
        if ph.meta.get("press") and not ph.meta.get("search"):
            lim = max(lim, self.p.press_force_n / self.p.arm_stiffness_n_per_m)
        return lim

    def _light_press(self, ph: Phase, goal: np.ndarray, tcp: np.ndarray) -> np.ndarray:
        """The goal of a move, except in a phase that feels for an opening (``Phase.meta["search"]``):
        there the hand goes at most ``search_press_mm`` below the seen robot hand, however far below
        the target is (a peg resting on the board is pressed lightly, not with all the push she has)."""
        if ph.meta.get("search"):
            goal = np.array(goal, dtype=float)
            goal[2] = max(goal[2], float(tcp[2]) - 1e-3 * self.p.search_press_mm)
        return goal

    def _near_object(self, goal, seen: Seen) -> bool:
        """Whether a free move to ``goal`` comes into the neighbourhood of a seen object (ends within
        ``near_object_mm`` of it, from farther away): the reach that approaches what it will touch.
        A move within the neighbourhood (a correction, a regrasp on a part in hand) is left to Fitts."""
        r = 1e-3 * self.p.near_object_mm
        return r > 0 and any(float(np.linalg.norm(o.pos - goal)) < r <= float(np.linalg.norm(o.pos - seen.tcp_pos))
                             for k, o in seen.scene.objects.items() if k != HAND_KEY)

    _moved_in_phase = False
    _settle_deadline: float | None = None

    def hand_pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if self.sub is None:
            return self.h_pos, self.h_rot
        return self.sub.pose(t)

    def tick(self, t: float, dt: float) -> HumanCommand:
        p = self.p
        seen = self.senses.seen(t)
        felt = self.senses.felt(t)
        force = felt[0] if felt is not None else seen.normal
        if not self.gave_up and t - self.t0 > p.give_up_s:
            self.state.gave_up = "give_up_time"
        if not self.gave_up:
            if self.skill is None and t >= self.next_look:
                self.skill = self.task.skill(seen.scene, self.hand)
                self.index = 0
                self._moved_in_phase = False
                self._start_phase(t, seen, force)
            ph = self.phase
            if ph is not None:
                if (self.sub is None or self.sub.done(t)) and t >= self.next_look:
                    self._look(t, seen)
                settled = bool(np.all(self.grip.settled()))
                if self.on_target and settled and self.reached_at is None:
                    self.reached_at = t
                if self.reached_at is not None and t - self.reached_at >= ph.hold_s - 1e-9:
                    if ph.done is None or ph.done(self._percept(seen, force, t)):
                        self._end_phase(t, "done")
                        self._moved_in_phase = False
                        self._start_phase(t, seen, force)
                elif t - self.phase_start > ph.timeout_s:
                    self._end_phase(t, "timeout")
                    self._moved_in_phase = False
                    self._start_phase(t, seen, force)
                self._check_slip(t, force, felt is not None)
                self._watch_grasp(t, seen)
        # fingers
        if felt is not None:
            ph = self.phase      # pushing the held part against a resistance (``Phase.meta["press"]``)
            pushing = bool(self.held and ph is not None and ph.meta.get("press"))
            self._c = self.grip.step(t, dt, self._closure_target, self._grip_target, felt[0], felt[1], pushing)
        else:
            self._c = self.grip.step(t, dt, self._closure_target, self._grip_target, seen.normal)
        self._charge(t, dt)
        pos, rot = self.hand_pose(t)
        idx = -1 if self.phase is None else self.index
        sub = self.sub
        if sub is None or sub.done(t):
            z = np.zeros(3)
            return HumanCommand(pos, rot, z, z, self._c.copy(), idx)
        return HumanCommand(pos, rot, sub.velocity(t), sub.acceleration(t), self._c.copy(), idx,
                            sub.angular_velocity(t), sub.angular_acceleration(t))

    def _charge(self, t: float, dt: float) -> None:
        """Charge this tick, ``[t, t + dt)``, to one activity and to the running phase's log entry."""
        sub, in_phase = self.sub, self.phase is not None
        self.ledger.charge(t, dt, classify(t, None if sub is None else sub.t_end, "" if sub is None else sub.kind,
                                           self._stop_until, in_phase, self.grip.activity(),
                                           self.reached_at is not None, self.gave_up),
                           len(self.state.phases) - 1 if in_phase else -1)

    def _check_slip(self, t: float, force, haptic: bool) -> None:
        ph = self.phase
        if ph is None or not self.held:
            self.lost_since = None
            return
        gripping = np.asarray(ph.grip_force) > 0
        if not gripping.any():
            return
        if np.any(np.asarray(force)[gripping] > self.p.touch_force_n):
            self.lost_since = None
            return
        self.lost_since = t if self.lost_since is None else self.lost_since
        notice = 1e-3 * (self.p.reflex_latency_ms if haptic else self.p.visual_reaction_ms)
        if t - self.lost_since >= notice:
            self.retry(t, "slipped")

    def _watch_grasp(self, t: float, seen: Seen) -> None:
        """What the eyes tell of a grasp, through either view, a visual reaction time after it is
        seen (``Senses.view.visible``: the smallest change that view shows): the held object
        sliding in the hand (its seen place relative to the seen hand moved since it was lifted)
        makes her grip harder (``grip.tighten``) — watched only without touch: with touch the
        slip is felt far sooner, and the felt-force grip answers it (vision adds nothing to the
        slip reflex, Johansson & Westling 1984); a squeezed object denting further (a task's
        ``<object>_dent`` scene value, m, its deepest wall deflection, deeper by a visible step
        than when last answered) makes her ease off (``grip.ease``). Each sighting is answered
        once; the reference is re-taken after."""
        ph, vis = self.phase, self.senses.view.visible
        gripping = ph is not None and bool(np.any(np.asarray(ph.grip_force) > 0))
        if not gripping or vis <= 0:
            self._slip_ref = self._seen_at = None
            self._dent_ref = 0.0
            return
        if self._seen_at is not None:
            if t >= self._seen_at[0]:
                what = self._seen_at[1]
                self._seen_at = self._slip_ref = None
                self.state.seen_reactions.append(what)
                self.grip.tighten() if what == "slip" else self.grip.ease()
            return
        dents = [v for k, v in seen.scene.values.items() if k.endswith("_dent")]
        if dents and max(dents) > self._dent_ref + vis:
            self._dent_ref = max(dents)
            self._seen_at = (t + 1e-3 * self.p.visual_reaction_ms, "dent")
            return
        if not self.held or self.senses.haptic:
            return
        seen = self.senses.seen(t, 0.0)     # hand and object as of one instant (no lag between them)
        objs = {k: o.pos for k, o in seen.scene.objects.items() if k != HAND_KEY}
        if not objs:
            return
        if self._slip_ref is None or self._slip_ref[0] != self.index:
            key = min(objs, key=lambda k: float(np.linalg.norm(objs[k] - seen.tcp_pos)))
            self._slip_ref = (self.index, key, float(objs[key][2] - seen.tcp_pos[2]))
            return
        _, key, ref = self._slip_ref
        if key in objs and ref - float(objs[key][2] - seen.tcp_pos[2]) > vis:
            self._seen_at = (t + 1e-3 * self.p.visual_reaction_ms, "slip")

    _slip_ref: tuple | None = None
    _seen_at: tuple | None = None
    _dent_ref = 0.0

    def outcome(self, t: float, success: bool) -> None:
        """Called by the collector every policy step: retry when the finished skill did not end in
        success within ``outcome_wait_s``."""
        if self.finished and not success and not self.gave_up and self.finished_at is not None \
                and t - self.finished_at > self.p.outcome_wait_s:
            self.retry(t, "not_done")


__all__ = ["HumanCommand", "HumanOperator", "HumanState", "PhaseLog"]
