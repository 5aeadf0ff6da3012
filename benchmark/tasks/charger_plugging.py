"""``charger_plugging``: take a two-prong wall charger out of its dock and plug it into a power
strip lying on the table, socket face up.

Mechanism. The charger is a free body: a housing box and two flat blade prongs (NEMA 1-15
geometry: 6.3 x 1.5 mm blades, 15.9 mm long, 12.7 mm apart), boxes all of them. The power strip
is a fixture whose top plate is built from boxes around two rectangular slots (real walls on
all four sides, ``slot_clearance`` per side) with a raised 45-degree bevelled rim around each
slot (``lead_in``: boxes turned about the slot edges), so a prong enters only when it is aligned
with its slot to within the clearance plus the lead-in, in position and yaw. Inside each slot,
``entry_depth`` below the face, sits the slot's contact spring, modelled as a block on a
vertical slide with dry friction (``frictionloss`` with the stiff friction constraint of
docs/stack_notes.md): the prong tip lands on it and has to push it down, so going deeper takes half
the ``insertion_force`` per prong, 10 N in all (docs/operator_model.md, USB Type-C figures as a
proxy, range 5-20 N). Below that force nothing moves; above it the
prongs slide in. The force reaches the prongs only through the pads' friction on the housing,
so the grip force sets how hard the charger can be pushed before it slips up in the fingers.

Randomisation: dock centre x 0.45-0.49 m, y -0.14..-0.08 m, yaw +-20 deg (the charger sits in it);
power strip x 0.53-0.57 m, y 0.05-0.11 m, yaw +-20 deg.

Skill: pinch the housing (hand pitched so thumb and fingers meet it at one height), lift, carry
the prongs over the slots, align them by what is seen (integrating the remaining error), seat
them by feel (press lightly on the face while circling outwards until they drop into the slot
entries), then push and squeeze harder.

Success: both prongs ``success_depth`` deep in their slots. Failures: ``dropped`` (out of the
hand and down on the table, or tipped over, after it left the dock), ``misaligned_timeout`` (time
ran out without an insertion).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from benchmark.sim.scene import TABLE_TOP

from ._reach import HandReach
from ._tools import (
    dry_friction,
    fixture,
    gentle_grasp,
    hold_closure,
    nearest_symmetric,
    place_fixture,
    plate_with_holes,
    tcp_for_object,
    tcp_pose,
    wrap_pi,
)
from .base import Percept, Phase, SceneState, Skill, Status, Task, TaskParams, register_task
from .common import GEOM, add_geom, add_object, set_free_pose, tilt_deg, top_grasp, uniform, yaw_of

#: a level pinch on a 20-40 mm part: hand pitch (fingers down), part axis ahead of the tcp, contact
#: height below the tcp (the hands' pad paths; same values as the screw tasks' ``PinchGeometry``)
PINCH_PITCH, PINCH_AHEAD, PINCH_BELOW = np.radians(35.0), 0.008, 0.010
#: prong tips this far above the face while aligning (m): clear of the 1.2 mm lead-in rims by more
#: than a careful hand's endpoint scatter (1-2 mm), so the blades do not drag over the face and
#: lever the part in the fingers while it is moved sideways; seating then lowers them by feel
ALIGN_HOVER = 0.005
#: prong tips this deep (m) below the face: inside the slot entries, above the contact springs
ENTRY_DEPTH = 0.0015
#: metal blades on brass springs: a stiff contact (~0.5 mm penetration when knocked in) so that a
#: 1.5 mm blade cannot sink into a part and be squeezed out sideways
HARD = (0.004, 1.0)


@dataclass
class ChargerPluggingParams(TaskParams):
    insertion_force: float = 10.0        # N, total force to push both prongs in (docs/operator_model.md, 5-20)
    housing_half: tuple = (0.013, 0.020, 0.020)   # m, half sizes of the charger body (26x40x40 mm, estimate)
    mass: float = 0.06                   # kg, a 20 W USB-C wall charger (estimate, 50-80 g)
    prong_width: float = 0.0063          # m, blade width (NEMA 1-15)
    prong_thickness: float = 0.0015      # m, blade thickness (NEMA 1-15)
    prong_length: float = 0.0159         # m, blade length (NEMA 1-15)
    prong_spacing: float = 0.0127        # m, blade centre distance (NEMA 1-15)
    slot_clearance: float = 0.0006       # m, slot clearance per side around a blade (estimate, 0.4-1)
    entry_depth: float = 0.003           # m, depth of the contact springs below the face (estimate)
    lead_in: float = 0.0012              # m, 45 deg bevelled rim around each slot (estimate, 1-1.5)
    face_height: float = 0.035           # m, socket face above the table (power strip, estimate)
    dock_height: float = 0.04            # m, charger dock top above the table (estimate)
    housing_friction: float = 0.8        # ABS housing vs skin (estimate, 0.5-1)
    success_depth: float = 0.0135        # m, prong depth counted as plugged in (85% of the blade)
    tip_deg: float = 45.0                # charger tilt counted as dropped (deg)
    max_duration_s: float = 30.0         # episode timeout (s)


@register_task
class ChargerPlugging(Task):
    name = "charger_plugging"
    Params = ChargerPluggingParams
    description = "take a two-prong charger from its dock and push it into a power strip (10 N insertion)"

    # -------------------------------------------------------------- scene
    def build(self, spec, hand):
        p = self.params
        self.hand = hand
        hx, hy, hz = p.housing_half
        s2 = p.prong_spacing / 2
        L = p.prong_length
        # the charger: origin at the centre of the housing's underside, prongs along -z
        b = add_object(spec, "charger", (0.47, -0.1, 0.2))
        fr = (p.housing_friction, 0.005, 0.0001)
        add_geom(b, "charger_housing", GEOM.mjGEOM_BOX, (hx, hy, hz), (0.93, 0.93, 0.9, 1), mass=p.mass * 0.95,
                 pos=(0, 0, hz), friction=fr)
        for i, y in enumerate((-s2, s2)):
            add_geom(b, f"charger_prong{i}", GEOM.mjGEOM_BOX, (p.prong_width / 2, p.prong_thickness / 2, L / 2),
                     (0.8, 0.7, 0.35, 1), mass=p.mass * 0.025, pos=(0, y, -L / 2), friction=(0.3, 0.005, 0.0001),
                     solref=list(HARD))
        # the dock: a block with two open-ended gaps the prongs hang in (loose, 4 mm for a 1.5 mm blade)
        dock = fixture(spec, "charger_dock")
        dh, gap = p.dock_height, 0.002
        grey = (0.3, 0.32, 0.36, 1)
        for i, (y0, y1) in enumerate(((-0.024, -s2 - gap), (-s2 + gap, s2 - gap), (s2 + gap, 0.024))):
            add_geom(dock, f"dock_{i}", GEOM.mjGEOM_BOX, (0.015, (y1 - y0) / 2, dh / 2), grey,
                     pos=(0, (y0 + y1) / 2, dh / 2))
        # the power strip: base, slotted top plate, one contact spring block per slot
        strip = fixture(spec, "socket")
        fh, depth = p.face_height, 0.024
        white = (0.95, 0.95, 0.95, 1)
        sx = p.prong_width / 2 + p.slot_clearance
        sy = p.prong_thickness / 2 + p.slot_clearance
        add_geom(strip, "socket_base", GEOM.mjGEOM_BOX, (0.03, 0.06, (fh - depth) / 2), white,
                 pos=(0, 0, (fh - depth) / 2))
        plate_with_holes(strip, "socket_plate", 0.03, 0.06, fh - depth, fh, [(0, -s2, sx, sy), (0, s2, sx, sy)], white,
                         solref=list(HARD))
        # lead-in: a bevelled rim around each slot (45 deg, ``lead_in`` high and wide), boxes
        # turned 45 deg about the edge whose inner faces funnel a prong tip into the slot
        c = p.lead_in
        h = c / np.sqrt(2)
        about_x = [np.cos(np.pi / 8), np.sin(np.pi / 8), 0, 0]
        about_y = [np.cos(np.pi / 8), 0, np.sin(np.pi / 8), 0]
        for i, y in enumerate((-s2, s2)):
            for k, sgn in enumerate((-1, 1)):
                add_geom(strip, f"socket_rim{i}_y{k}", GEOM.mjGEOM_BOX, (sx + c, h, h), white,
                         pos=(0, y + sgn * (sy + c), fh), quat=about_x, solref=list(HARD))
                add_geom(strip, f"socket_rim{i}_x{k}", GEOM.mjGEOM_BOX, (h, sy + c, h), white,
                         pos=(sgn * (sx + c), y, fh), quat=about_y, solref=list(HARD))
        self.block_height = 0.006
        travel = depth - p.entry_depth - self.block_height - 0.001
        self.block_joints = []
        for i, y in enumerate((-s2, s2)):
            blk = strip.add_body(name=f"socket_contact{i}", pos=[0, y, fh - p.entry_depth - self.block_height / 2])
            j = blk.add_joint(name=f"socket_contact{i}_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1],
                              range=[-travel, 0.0], limited=mujoco.mjtLimited.mjLIMITED_TRUE)
            dry_friction(j, p.insertion_force / 2, armature=0.05)
            add_geom(blk, f"socket_contact{i}", GEOM.mjGEOM_BOX, (sx - 0.0003, sy - 0.0003, self.block_height / 2),
                     (0.75, 0.55, 0.3, 1), mass=0.003, friction=(0.3, 0.005, 0.0001), solref=list(HARD))
            spec.add_exclude(bodyname1="socket", bodyname2=f"socket_contact{i}")
            self.block_joints.append(j.name)
        add_geom(strip, "socket_mark", GEOM.mjGEOM_BOX, (0.004, 0.004, 0.0005), (0.9, 0.2, 0.2, 1),
                 pos=(0.02, -0.045, fh + 0.0005), collide=False)
        # prong tips in the charger frame
        self.tips = np.array([[0, -s2, -L], [0, s2, -L]])
        self.slots = np.array([[0, -s2, fh], [0, s2, fh]])

    def bind(self, model):
        self.reach = HandReach.of(model, self.hand, n=81)
        self.cid = model.body("charger").id
        self.sock = model.body("socket").id
        self.block_q = np.array([model.jnt_qposadr[model.joint(j).id] for j in self.block_joints])

    def reset(self, model, data, rng):
        p = self.params
        dxy = uniform(rng, (0.45, -0.14), (0.49, -0.08))
        dyaw = rng.uniform(-np.radians(20), np.radians(20))
        sxy = uniform(rng, (0.53, 0.05), (0.57, 0.11))
        syaw = rng.uniform(-np.radians(20), np.radians(20))
        place_fixture(model, data, "charger_dock", (*dxy, TABLE_TOP), dyaw)
        place_fixture(model, data, "socket", (*sxy, TABLE_TOP), syaw)
        set_free_pose(model, data, "charger", (*dxy, TABLE_TOP + p.dock_height + 0.0005), yaw=dyaw)
        data.qpos[self.block_q] = 0.0
        self.dock_xy = np.array(dxy)
        self.left_dock = False

    # -------------------------------------------------------------- evaluation
    def _frames(self, data):
        Rc = data.xmat[self.cid].reshape(3, 3)
        Rs = data.xmat[self.sock].reshape(3, 3)
        return data.xpos[self.cid], Rc, data.xpos[self.sock], Rs

    def prong_depths(self, data) -> np.ndarray:
        """Depth (m) of each prong tip below the socket face, 0 where the tip is not inside its
        slot's opening (|x|, |y| in the socket frame within the slot)."""
        pc, Rc, ps, Rs = self._frames(data)
        tips = pc + self.tips @ Rc.T
        local = (tips - ps) @ Rs                              # (2, 3) in the socket frame
        # either prong may be in either slot (the plug is symmetric)
        p = self.params
        sx = p.prong_width / 2 + p.slot_clearance + 0.001
        sy = p.prong_thickness / 2 + p.slot_clearance + 0.001
        out = np.zeros(2)
        for i in range(2):
            d = np.abs(local[i, None, :2] - self.slots[:, :2])
            inside = np.any((d[:, 0] <= sx) & (d[:, 1] <= sy))
            out[i] = max(0.0, self.params.face_height - local[i, 2]) if inside else 0.0
        return out

    def dropped(self, data) -> bool:
        pc, Rc, _, _ = self._frames(data)
        if not self.left_dock:
            if pc[2] - TABLE_TOP > self.params.dock_height + self.params.prong_length + 0.005:
                self.left_dock = True
            return False
        low = pc[2] - TABLE_TOP < 0.02                     # housing underside near the table
        return bool(low or tilt_deg(Rc) > self.params.tip_deg)

    def status(self, model, data, t):
        if np.all(self.prong_depths(data) >= self.params.success_depth):
            return Status.success()
        if self.dropped(data):
            return Status.failure("dropped")
        return Status.running()

    def timeout_reason(self, model, data):
        return "misaligned_timeout"

    def perceive(self, model, data):
        d = self.prong_depths(data)
        return SceneState(
            {"charger": self.body_pose(model, data, "charger"), "socket": self.body_pose(model, data, "socket"),
             "dock": self.body_pose(model, data, "charger_dock"), "hand": tcp_pose(model, data)},
            {"prong_depth": float(d.min()), "prong_length": self.params.prong_length, "lead_in": self.params.lead_in,
             "face_height": self.params.face_height, "housing_height": 2 * self.params.housing_half[2]})

    # -------------------------------------------------------------- plan
    def skill(self, scene: SceneState, hand) -> Skill:
        ch = scene.objects["charger"]
        v = scene.values
        L, H, fh = v["prong_length"], v["housing_height"], v["face_height"]
        # pinch across the housing's thin side, 15 mm below its top. With the palm level the
        # thumb meets a part ~3 cm lower than the fingers; pitching the hand (fingers down) and
        # holding the part a little ahead of the tcp brings both contacts to the same height
        yaw = wrap_pi(yaw_of(ch.mat), np.pi)
        rot = top_grasp(yaw, PINCH_PITCH)
        heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        grasp = ch.pos + ch.mat[:, 2] * (H - 0.015) - PINCH_AHEAD * heading + [0, 0, PINCH_BELOW]
        close = np.array([1.0, 1.0, 1.0, 0.0, 0.0])
        hx, hy, hz = self.params.housing_half

        def housing(pts):       # signed distance to the housing box (charger frame, origin at its underside)
            q = np.abs((pts - ch.pos) @ ch.mat - [0.0, 0.0, hz]) - [hx, hy, hz]
            return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(np.max(q, axis=-1), 0.0)
        # pre-shape the hand to the housing seen (the fingers slow down into the object, not into
        # the closed pinch) and close the last bit gently: arriving at full closing speed the pads
        # knock the 60 g part over in the dock before the felt force can stop them
        contact = self.reach.contact_closure(grasp, rot, housing, interpolate=False)
        held = hold_closure(close, contact)
        hold = np.array([8.0, 4.0, 4.0, 0.0, 0.0])
        push = np.array([14.0, 7.0, 7.0, 0.0, 0.0])      # squeeze harder to push it in

        trim = np.zeros(3)       # learnt horizontal offset between commanded and reached tcp
        press = {"felt": 0.0, "sink": 0.0}     # felt grip (N) while seating, how far to press (m)

        def plug_goal(height: float, learn: bool = True, spiral: bool = False, leash: float = 0.004,
                      stop_in_slots: bool = False):
            """tcp pose that puts the prong tips ``height`` above (negative: below) the face,
            aligned with the slots, from the perceived grasp (charger and hand as seen now). The
            arm's impedance servo settles a millimetre or so short of a target under the hand's
            load; the operator corrects by what they see: the horizontal residual is integrated
            into ``trim`` (at most ``leash`` away from where the phase started). ``stop_in_slots``: once
            the prong tips are seen inside the slot entries, stay where the hand is. ``spiral``: feel for
            the slots as people do with a plug, circling
            outwards around the aligned pose (0.7 mm per turn, a turn a second, up to 4 mm) while
            pressing lightly on the face, regulated by the felt grip."""
            calls = [0]
            start = {}

            def f(s: SceneState):
                so, c, h = s.objects["socket"], s.objects["charger"], s.objects["hand"]
                if stop_in_slots and s.values["prong_depth"] >= ENTRY_DEPTH:
                    # the blades dropped into the slot entries while hovering low (the hand's
                    # endpoint scatter): the slots have aligned them; stay, since moving on
                    # sideways would lever the part in the fingers (``aligned`` then ends the phase)
                    return h.pos.copy(), h.mat.copy()
                R_goal = nearest_symmetric(so.mat, c.mat, 2)
                local = np.array([0.0, 0.0, fh + L + height])
                if spiral:
                    k = calls[0]
                    calls[0] += 1
                    r = min(0.004, 0.00008 * k)
                    # press by feel: sink while the fingers feel little more than the grip, back
                    # off when the charger is pushed hard into them (it is stuck on the face)
                    extra = press["felt"] - press.get("base", press["felt"])
                    press["sink"] = float(np.clip(press["sink"] + (0.00005 if extra < 6.0 else 0.0)
                                                  - (0.0001 if extra > 12.0 else 0.0), 0.0, 0.003))
                    local += [r * np.cos(0.7 * k), r * np.sin(0.7 * k), -press["sink"]]
                pos, R = tcp_for_object(h, c, so.pos + so.mat @ local, R_goal)
                if learn:
                    t0 = start.setdefault("trim", trim.copy())
                    e = pos - h.pos
                    if np.hypot(e[0], e[1]) < 0.004:     # near the goal: fine correction only
                        trim[:2] = np.clip(trim[:2] + 0.3 * e[:2], np.maximum(t0[:2] - leash, -0.004),
                                           np.minimum(t0[:2] + leash, 0.004))
                return pos + trim, R
            return f

        def inserted(pc: Percept) -> bool:      # the housing sits on the slots' rims
            return pc.scene.values["prong_depth"] >= L - v["lead_in"] - 0.001

        def seated(pc: Percept) -> bool:
            # (called every step once the prongs are down at the face, within the phase's tol:
            # also what the fingers feel, for the next target)
            press["felt"] = float(np.sum(pc.fingertip_force[:3]))
            # both prong tips inside their slots (they drop into the entry above the springs), or
            # time to push anyway (the phase's timeout, when the hand never got down that far)
            return pc.scene.values["prong_depth"] >= ENTRY_DEPTH or pc.phase_time > 10.0

        def carried(pc: Percept) -> bool:
            press["base"] = float(np.sum(pc.fingertip_force[:3]))      # the grip felt in free air
            return True

        def aligned(pc: Percept) -> bool:
            if pc.scene.values["prong_depth"] >= ENTRY_DEPTH:      # dropped into the slots already
                return True
            so, c = pc.scene.objects["socket"], pc.scene.objects["charger"]
            tip_mid = c.pos - c.mat[:, 2] * L
            err = (tip_mid - so.pos) @ so.mat
            dyaw = wrap_pi(yaw_of(so.mat.T @ c.mat), np.pi)
            # good enough, or as good as it gets: after a few seconds an operator pushes anyway
            # (the slot walls either guide the prongs in or stop them at the face)
            return bool(np.hypot(err[0], err[1]) < 0.0006 and abs(dyaw) < np.radians(1.5)) or pc.phase_time > 4.0

        # a re-plan (a retry after an insert that timed out) with the plug still in the hand: lift it
        # off the face and try again from the carry, instead of opening the hand to re-grasp it
        # (off its dock, not down on the table, the hand round it: a push may have slid it in the pinch)
        in_hand = (np.hypot(*(ch.pos - scene.objects["dock"].pos)[:2]) > 0.03 and ch.pos[2] - TABLE_TOP > 0.02
                   and np.linalg.norm(scene.objects["hand"].pos - ch.pos) < 0.05)
        acquire = [] if in_hand else [
            Phase("approach", grasp + [0, 0, 0.08], rot, tol=0.01),
            Phase("descend", grasp, rot, tol=0.004, speed=0.12),
            *gentle_grasp(grasp, rot, held, hold, contact, hold_s=0.6, tol=0.006),
            Phase("lift", grasp + [0, 0, 0.06], rot, closure=close, grip_force=hold, speed=0.08, tol=0.01,
                  hold_s=0.2),
        ]
        return Skill([
            *acquire,
            Phase("carry", grasp, rot, closure=close, grip_force=hold, speed=0.15, tol=0.006,
                  update=plug_goal(0.03, learn=False), done=carried),
            Phase("align", grasp, rot, closure=close, grip_force=hold, speed=0.04, tol=0.0015, hold_s=0.3,
                  timeout_s=6.0, update=plug_goal(ALIGN_HOVER, stop_in_slots=True), done=aligned),
            # seat: come down until the prongs rest on the face (tol: the goal is below it; with a
            # tighter tol a person pushes on at the blocked hand, with a looser one she never comes
            # down from the hover), press lightly by feel until they drop into the slot entries
            Phase("seat", grasp, rot, closure=close, grip_force=hold, speed=0.02, tol=0.004, timeout_s=10.0,
                  update=plug_goal(-ENTRY_DEPTH, learn=False, spiral=True), done=seated, meta={"press": True}),
            Phase("insert", grasp, rot, closure=close, grip_force=push, speed=0.01, tol=0.002, hold_s=0.3,
                  timeout_s=8.0, update=plug_goal(-L - 0.004), done=inserted, meta={"press": True}),
        ])

