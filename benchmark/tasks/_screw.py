"""Private helpers of the screw tasks (``cap_twisting``, ``nut_tightening``): a thread as a hinge
and a slide on the same axis tied by a stiff joint equality, and the regrasp-twist cycle of a
skill (grasp, turn the wrist about the vertical = Panda joint 7, release, turn back).

Thread (docs/stack_notes.md, "Screw coupling"): ``slide = polycoef[0] + polycoef[1] * hinge`` with
``polycoef[1] = lead / 2 pi``; ``solref = (0.004, 1)`` and a stiff impedance keep the pitch
within 2 %. Such a coupling is stiff axially but, by the lead, very soft in rotation: its torque
against a turn that the axial motion cannot follow is ``(lead / 2 pi)^2 k_axial`` (about
0.02 N m/rad for an M20 thread), so a seat that stops the axial motion would not stop the turn.
Stops along the thread (the closed cap, the seated nut) are therefore hinge limits.
``data.eq_active[eq] = 0`` releases the thread at run time (the cap at the top of its thread).
Thread friction is dry friction on the hinge (``frictionloss``) with the
stiff friction constraint of docs/stack_notes.md ("Dry friction on a slide") so that a sub-threshold
torque does not creep.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from .base import Percept, Phase, SceneState
from .common import top_grasp

#: half the forearm rotation a twist uses, rad: the functional arc of daily activities is 50 deg of
#: pronation to 50 deg of supination (Morrey, Askew & Chao, J Bone Joint Surg Am 63:872, 1981)
TWIST_HALF_ARC = np.radians(50.0)
THREAD_SOLREF = (0.004, 1.0)
#: impedance at MuJoCo's maximum (0.9999): with (0.99, 0.999) a 20 N push on a nut held by its
#: thread friction violates the coupling by 1.6 mm, with these 0.16 mm (measured)
THREAD_SOLIMP = (0.999, 0.9999, 0.0001, 0.5, 2.0)
LIMIT_SOLREF = (0.004, 1.0)
LIMIT_SOLIMP = (0.99, 0.9999, 0.001, 0.5, 2.0)
FRICTION_SOLREF = (0.004, 1.0)
FRICTION_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class ScrewJoints:
    slide: str
    hinge: str
    equality: str


def add_screw(spec: mujoco.MjSpec, body, name: str, lead: float, friction: float, *, hinge_sign: float = 1.0,
              hinge_range=(0.0, 200.0), slide_range=(-0.2, 0.2), hinge_armature: float = 2e-4,
              slide_armature: float = 1e-3) -> ScrewJoints:
    """Give ``body`` a vertical slide and hinge (about ``hinge_sign`` * z) coupled as a screw:
    one turn of the hinge (positive angle) moves the slide by ``lead`` (m, signed).
    ``friction``: thread friction torque (N m) as hinge ``frictionloss``."""
    slide = body.add_joint(name=f"{name}_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1],
                           range=list(slide_range), limited=mujoco.mjtLimited.mjLIMITED_TRUE)
    slide.armature = slide_armature
    hinge = body.add_joint(name=f"{name}_hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, hinge_sign],
                           range=list(hinge_range), limited=mujoco.mjtLimited.mjLIMITED_TRUE)
    hinge.armature = hinge_armature
    hinge.solref_limit = list(LIMIT_SOLREF)
    hinge.solimp_limit = list(LIMIT_SOLIMP)
    hinge.frictionloss = friction
    hinge.solref_friction = list(FRICTION_SOLREF)
    hinge.solimp_friction = list(FRICTION_SOLIMP)
    eq = spec.add_equality(name=f"{name}_thread", type=mujoco.mjtEq.mjEQ_JOINT, name1=slide.name, name2=hinge.name)
    eq.data = np.array([0.0, lead / (2 * np.pi)] + [0.0] * (len(eq.data) - 2))
    eq.solref = list(THREAD_SOLREF)
    eq.solimp = list(THREAD_SOLIMP)
    return ScrewJoints(slide.name, hinge.name, eq.name)


class ScrewState:
    """Run-time access to one screw: joint positions, the thread equality, its axial load."""

    def __init__(self, model: mujoco.MjModel, joints: ScrewJoints):
        self.model = model
        self.slide_q = int(model.jnt_qposadr[model.joint(joints.slide).id])
        self.hinge_q = int(model.jnt_qposadr[model.joint(joints.hinge).id])
        self.slide_v = int(model.jnt_dofadr[model.joint(joints.slide).id])
        self.hinge_v = int(model.jnt_dofadr[model.joint(joints.hinge).id])
        self.hinge_id = int(model.joint(joints.hinge).id)
        self.eq = int(model.equality(joints.equality).id)
        self.lead = float(model.eq_data[self.eq, 1] * 2 * np.pi)

    def angle(self, data: mujoco.MjData) -> float:
        return float(data.qpos[self.hinge_q])

    def rise(self, data: mujoco.MjData) -> float:
        return float(data.qpos[self.slide_q])

    def engaged(self, data: mujoco.MjData) -> bool:
        return bool(data.eq_active[self.eq])

    def stop_torque(self, data: mujoco.MjData) -> float:
        """Torque (N m) that turns the part against a stop: while the hinge's limit is active, the
        hinge's share of the thread's and the stop's constraint forces (limit, dry friction, the
        screw equality), 0 otherwise. The limit row alone is not it: at rest MuJoCo shares a
        static torque between the limit and the dry-friction rows in no physical proportion
        (0.06 N m applied to a seated nut: 0.114 in the limit and -0.054 in the friction, measured)."""
        n = data.nefc
        if n == 0:
            return 0.0
        typ, ids = data.efc_type[:n], data.efc_id[:n]
        lim = (typ == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT) & (ids == self.hinge_id)
        if not lim.any():
            return 0.0
        rows = (lim | ((typ == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF) & (ids == self.hinge_v))
                | ((typ == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (ids == self.eq)))
        res = np.zeros(self.model.nv)
        mujoco.mj_mulJacTVec(self.model, data, res, np.where(rows, data.efc_force[:n], 0.0))
        return float(abs(res[self.hinge_v]))

    def axial_load(self, data: mujoco.MjData) -> float:
        """Magnitude of the thread's constraint force along the axis (N): the load on the flanks."""
        n = data.nefc
        if n == 0 or not data.eq_active[self.eq]:
            return 0.0
        eq_rows = data.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        rows = np.flatnonzero(eq_rows & (data.efc_id[:n] == self.eq))
        return float(np.abs(data.efc_force[rows]).sum()) if rows.size else 0.0


@dataclass(frozen=True)
class PinchGeometry:
    """Where to put the tcp for a pinch on a short round or hexagonal part of radius ~15-20 mm.

    The opened thumb hangs below and behind the grasp centre and closes mostly upwards, the
    fingers close from above and in front: with the palm level the thumb meets a 38 mm cap ~4 cm
    below the fingers. Pitching the hand by ``pitch`` (fingers down) and holding the part's axis
    ``ahead`` in front of the tcp brings both contacts to the same height, ``below`` under the
    tcp (measured on the xhand and inspire pad paths; both hands within 5 mm)."""

    pitch: float = np.radians(35.0)
    ahead: float = 0.008
    below: float = 0.010


def hand_yaw(mat: np.ndarray) -> float:
    """Heading of the fingers (the palm's z axis) about the world vertical."""
    return float(np.arctan2(mat[1, 2], mat[0, 2]))


def pinch_pose(axis_pos, yaw: float, geo: PinchGeometry) -> tuple[np.ndarray, np.ndarray]:
    """tcp pose pinching a part whose axis passes through ``axis_pos`` (contact height)."""
    rot = top_grasp(yaw, geo.pitch)
    heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    pos = np.asarray(axis_pos, dtype=float) - geo.ahead * heading + np.array([0.0, 0.0, geo.below])
    return pos, rot


def arc_update(axis_of: Callable[[SceneState], np.ndarray], yaw_of_scene: Callable[[SceneState], float],
               geo: PinchGeometry, step: float = np.radians(20.0), press: float | None = None):
    """``Phase.update``: turn the hand about the part's (vertical) axis towards the heading
    ``yaw_of_scene(scene)``, a step ahead of the perceived hand heading, so the tcp follows the arc
    rather than the chord. ``press`` (m) given: the part is held, and the tcp is commanded that far
    below where the hand is now (perceived) instead of at the part's seen height: 0 holds the
    height (the hand neither lifts nor pushes what it holds; servoing it to the seen part would
    pull up a part that rises with the hand, and the bottle with it), > 0 lets the arm's stiffness
    push the part down with a steady force."""
    def update(scene: SceneState):
        goal = yaw_of_scene(scene)
        hand = scene.objects["hand"]
        now = hand_yaw(hand.mat)
        d = goal - now
        nxt = goal if abs(d) <= step else now + np.sign(d) * step
        pos, rot = pinch_pose(axis_of(scene), nxt, geo)
        if press is not None:
            pos[2] = hand.pos[2] - press
        return pos, rot

    return update


def twist_cycles(n: int, axis_of: Callable[[SceneState], np.ndarray], geo: PinchGeometry,
                 yaw_from: Callable[[SceneState], float], yaw_to: float, closure: np.ndarray, grip: np.ndarray,
                 release_closure: np.ndarray, stop: Callable[[SceneState], bool], scene: SceneState,
                 press: float = 0.0, hold_s: float = 0.3, turn_tol: float = 0.015) -> list[Phase]:
    """``n`` regrasp cycles: close on the part at heading ``yaw_from(scene)``, turn the wrist to
    ``yaw_to`` about the part's vertical axis ``axis_of(scene)`` (a point on it at contact height),
    open to ``release_closure``, turn back. Targets are re-computed from the perceived scene every
    step (the part moves along its axis as it turns; a hexagon is regrasped on its flats). The
    fingers close on the part at its seen height: holding the hand's own height instead, the
    regrasps drifted cycle by cycle (cap, XHand: seed 0 down until the pads closed on the bottle's
    neck under the cap and the lift pulled the bottle out; seed 2 up off the cap after the open
    fingers caught the neck turning back). Squeezing and turning, the hand holds its height
    (``press=0``): the part held rises with the hand, and servoing the hand to the part's seen
    height would chase it up, pulling the bottle from its holder.

    ``stop(scene)`` is the perceived end condition (e.g. the cap's thread is off): every phase of
    the cycles is skipped once it holds, so the hand leaves the cycles still holding the part.
    ``press``: while squeezing and turning the tcp is commanded this far (m) below the perceived
    hand, so the arm's stiffness pushes the part down (0: the hand holds its height while it holds
    the part). ``scene``: the scene at planning time.

    The squeeze and turn phases carry ``meta["thread"]``: the part is held on its thread, which
    fixes where it is, so what the fingers feel of it is the thread's reaction (and the press), not
    the weight of something carried.
    """
    def skip(p: Percept) -> bool:
        return stop(p.scene)

    def fixed_to(_s: SceneState) -> float:
        return yaw_to

    nominal_from = pinch_pose(axis_of(scene), yaw_from(scene), geo)
    nominal_to = pinch_pose(axis_of(scene), yaw_to, geo)
    phases = []
    for i in range(n):
        phases += [
            # guarded closing without a force target, then the squeeze: the force-informed offset
            # is applied from the contact posture (applied while closing, it is spent in free motion)
            Phase(f"grasp_{i}", *nominal_from, closure=closure, tol=0.006, timeout_s=3.0, skip_if=skip,
                  update=arc_update(axis_of, yaw_from, geo), meta={"touch": True}),
            Phase(f"squeeze_{i}", *nominal_from, closure=closure, grip_force=grip, tol=0.006, hold_s=hold_s,
                  timeout_s=3.0, skip_if=skip, update=arc_update(axis_of, yaw_from, geo, press=press),
                  meta={"thread": True}),
            # the turn is judged by the hand's heading: the held part fixes where the hand can be, off
            # the pinch pose by as far as the fingers wind up under the part's torque (6-10 mm at the
            # end of a cap turn, measured; at 6 mm the turn and the release ended on their timeouts)
            Phase(f"turn_{i}", *nominal_to, closure=closure, grip_force=grip, tol=turn_tol, timeout_s=4.0,
                  skip_if=skip, update=arc_update(axis_of, fixed_to, geo, press=press), meta={"thread": True}),
            # opening the fingers where the turn left the hand
            Phase(f"release_{i}", *nominal_to, closure=release_closure, tol=turn_tol, timeout_s=2.0, skip_if=skip,
                  update=arc_update(axis_of, fixed_to, geo)),
            Phase(f"back_{i}", *nominal_from, closure=release_closure, tol=0.006, timeout_s=4.0, skip_if=skip,
                  update=arc_update(axis_of, yaw_from, geo)),
        ]
    return phases


def held(p: Percept, fingers=(0, 1, 2), force: float = 0.4) -> bool:
    """The operator feels the part between thumb and fingers."""
    f = np.asarray(p.fingertip_force)
    return bool(f[fingers[0]] > force and max(f[i] for i in fingers[1:]) > force)
