"""``syringe_pressing``: pick a partly filled syringe out of its rack and press the plunger home
with the thumb while the fingers hold the barrel.

Mechanism. The barrel is a free body (a 20 ml syringe: 19 mm bore, 21 mm outside, estimate);
the plunger is a child body on a slide along the barrel's axis with the ISO 7886-1 break-loose /
glide force as dry friction (``frictionloss`` 4 N, docs/operator_model.md, range 2-10 N; armature,
``solreffriction`` and ``solimpfriction`` as docs/stack_notes.md "Dry friction on a slide", so a
push below the threshold does not creep) and a small viscous term for the water leaving the
nozzle. The water expelled is the plunger travel times the bore area (a task scalar).

The hand holds the syringe end to end, the way the KineDex hands can: the thumb pad on the
plunger's thumb rest, the index and middle pads on the barrel's front end (the luer tip passes
between them), the hand pitched so that the thumb closes along the syringe's axis. Holding
with a few newtons (below break-loose) carries the syringe; raising the thumb's force target
pushes the plunger in against the friction, and the fingers' force holds the barrel against the
same friction. Everything the plunger feels comes through the pads' contacts: with the hand
replaying joint positions and no force targets the thumb rests on the plunger without pressing.

Randomisation: rack (and syringe) x 0.49-0.53 m, y -0.03..0.03 m, yaw +-15 deg.

Success: plunger travel >= ``success_travel`` of the stroke while the barrel is held off the rack
and has not moved in the hand. Failures: ``barrel_slipped`` (barrel moved more than
``slip_threshold`` relative to the hand, or turned by more than ``slip_deg``, while touched),
``dropped`` (back down on the rack or the table after the lift), ``knocked_off`` (pushed off
the rack's rails before the lift: moved more than ``knock_threshold`` from its rest), ``timeout``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from benchmark.sim.contact import ContactReader, add_contact_sensor
from benchmark.sim.geometry import axis_angle_mat, mat_to_quat
from benchmark.sim.scene import TABLE_TOP

from ._tools import (
    dry_friction,
    fixture,
    place_fixture,
    tcp_pose,
)
from .base import Phase, SceneState, Skill, Status, Task, TaskParams, register_task
from .common import GEOM, add_geom, add_object, free_qpos_adr, top_grasp, uniform, yaw_of

#: cylinder axis (z) along the syringe's x axis
ALONG_X = mat_to_quat(axis_angle_mat((0, 1, 0), np.pi / 2))

#: where the hand holds the syringe, in the hand's heading frame (x along the fingers' heading,
#: z up) relative to the tcp: with the hand pitched by SYRINGE_PITCH (fingers down) the thumb
#: pad moves almost horizontally along the syringe's axis while it closes, the index and middle
#: pads face straight back at 4.5-5.5 cm ahead (both hands' pad paths, within a few millimetres)
SYRINGE_PITCH = np.radians(40.0)
FRONT_AHEAD = 0.052      # m, barrel's front face ahead of the tcp
AXIS_BELOW = 0.014       # m, syringe axis below the tcp


@dataclass
class SyringePressingParams(TaskParams):
    break_loose: float = 4.0             # N, plunger break-loose/glide force (docs/operator_model.md, 2-10)
    nozzle_damping: float = 60.0         # N s/m, water through the luer tip (orifice estimate, 20-120)
    bore: float = 0.0095                 # m, barrel inner radius (20 ml syringe, estimate)
    barrel_radius: float = 0.0105        # m, barrel outer radius (20 ml syringe)
    barrel_length: float = 0.050         # m, flange to front face (estimate)
    stroke: float = 0.020                # m, plunger travel from the fill mark to home (5.7 ml, estimate)
    head_radius: float = 0.011           # m, plunger thumb rest (estimate)
    barrel_mass: float = 0.012           # kg, barrel + water (estimate)
    plunger_mass: float = 0.006          # kg (estimate)
    friction: float = 0.8                # PP syringe vs skin (estimate, 0.5-1)
    rack_axis_height: float = 0.035      # m, syringe axis above the table in the rack (estimate)
    lift_height: float = 0.06            # m, lift before pressing (task definition)
    success_travel: float = 0.9          # fraction of the stroke pressed for success
    slip_threshold: float = 0.012        # m, barrel displacement in the hand counted as slipped
    slip_deg: float = 20.0               # deg, barrel rotation in the hand counted as slipped
    knock_threshold: float = 0.02        # m, barrel moved off its rest in the rack before the lift (off the rails)
    max_duration_s: float = 30.0         # episode timeout (s)


@register_task
class SyringePressing(Task):
    name = "syringe_pressing"
    Params = SyringePressingParams
    description = "lift a syringe from its rack and press the plunger home with the thumb (4 N break-loose)"

    # -------------------------------------------------------------- scene
    def build(self, spec, hand):
        p = self.params
        r, Lb = p.barrel_radius, p.barrel_length
        fr = (p.friction, 0.005, 0.0001)
        clear = (0.85, 0.92, 0.97, 0.7)
        # barrel frame: origin on the axis at the flange, +x towards the luer tip
        b = add_object(spec, "syringe", (0.5, 0.0, 0.1))
        add_geom(b, "barrel", GEOM.mjGEOM_CYLINDER, (r, Lb / 2), clear, mass=p.barrel_mass * 0.85,
                 pos=(Lb / 2, 0, 0), quat=ALONG_X, friction=fr)
        add_geom(b, "barrel_flange", GEOM.mjGEOM_BOX, (0.001, 0.018, r + 0.002), clear, mass=p.barrel_mass * 0.1,
                 pos=(-0.001, 0, 0), friction=fr)
        add_geom(b, "barrel_water", GEOM.mjGEOM_CYLINDER, (p.bore - 0.0005, Lb / 2 - 0.002), (0.4, 0.6, 0.95, 0.5),
                 pos=(Lb / 2, 0, 0), quat=ALONG_X, collide=False)
        # the luer tip is drawn but does not collide: it passes between the index and middle pads
        add_geom(b, "luer_tip", GEOM.mjGEOM_CYLINDER, (0.002, 0.004), clear, mass=p.barrel_mass * 0.05,
                 pos=(Lb + 0.004, 0, 0), quat=ALONG_X, collide=False)
        # plunger: its slide q = travel (0 = filled, stroke = home); origin at the thumb rest's front
        rod_out = p.stroke + 0.006
        pl = b.add_body(name="plunger", pos=[-rod_out, 0, 0])
        j = pl.add_joint(name="plunger_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0],
                         range=[0.0, p.stroke], limited=mujoco.mjtLimited.mjLIMITED_TRUE)
        dry_friction(j, p.break_loose, armature=0.05)
        j.solref_limit = [0.004, 1.0]          # the seal bottoms out hard at the end of the stroke
        j.damping = [p.nozzle_damping, 0, 0] if hasattr(j.damping, "__len__") else p.nozzle_damping
        white = (0.95, 0.95, 0.95, 1)
        add_geom(pl, "plunger_head", GEOM.mjGEOM_CYLINDER, (p.head_radius, 0.0015), white, mass=p.plunger_mass * 0.4,
                 pos=(-0.0015, 0, 0), quat=ALONG_X, friction=fr)
        add_geom(pl, "plunger_rod", GEOM.mjGEOM_BOX, ((rod_out + 0.01) / 2, 0.003, 0.003), white,
                 mass=p.plunger_mass * 0.4, pos=((rod_out + 0.01) / 2, 0, 0))
        add_geom(pl, "plunger_seal", GEOM.mjGEOM_CYLINDER, (p.bore - 0.0003, 0.003), (0.2, 0.2, 0.22, 1),
                 mass=p.plunger_mass * 0.2, pos=(rod_out + 0.013, 0, 0), quat=ALONG_X, collide=False)
        spec.add_exclude(bodyname1="syringe", bodyname2="plunger")
        # the rack: two rails under the barrel (a V-rest), between the flange and the front
        rack = fixture(spec, "syringe_rack")
        h, half_gap = p.rack_axis_height, 0.006
        rail_top = h - np.sqrt(r**2 - half_gap**2)
        grey = (0.35, 0.37, 0.4, 1)
        for i, y in enumerate((-half_gap - 0.004, half_gap + 0.004)):
            add_geom(rack, f"rack_rail{i}", GEOM.mjGEOM_BOX, (0.012, 0.004, rail_top / 2), grey,
                     pos=(0.022, y, rail_top / 2))
        add_contact_sensor(spec, "syringe_hand", "syringe", hand.palm_body, num=1)
        self.front = np.array([Lb, 0.0, 0.0])

    def bind(self, model):
        self.sid = model.body("syringe").id
        self.plunger_q = int(model.jnt_qposadr[model.joint("plunger_slide").id])
        self.touch = ContactReader(model, "syringe_hand")

    def reset(self, model, data, rng):
        p = self.params
        xy = uniform(rng, (0.49, -0.03), (0.53, 0.03))
        yaw = rng.uniform(-np.radians(15), np.radians(15))
        place_fixture(model, data, "syringe_rack", (*xy, TABLE_TOP), yaw)
        a = free_qpos_adr(model, "syringe")
        data.qpos[a:a + 3] = (*xy, TABLE_TOP + p.rack_axis_height + 0.0003)
        data.qpos[a + 3:a + 7] = mat_to_quat(axis_angle_mat((0, 0, 1), yaw))
        data.qpos[self.plunger_q] = 0.0
        self.rest_z = TABLE_TOP + p.rack_axis_height
        self.rest_xy = np.array(xy, dtype=float)
        self.lifted = False
        self.grip_ref = None            # barrel pose in the tcp frame when the lift completed

    # -------------------------------------------------------------- evaluation
    def travel(self, data) -> float:
        return float(data.qpos[self.plunger_q])

    def _in_hand(self, model, data):
        """Barrel position and rotation in the tcp frame."""
        s = model.site("tcp").id
        R = data.site_xmat[s].reshape(3, 3)
        return R.T @ (data.xpos[self.sid] - data.site_xpos[s]), R.T @ data.xmat[self.sid].reshape(3, 3)

    def status(self, model, data, t):
        p = self.params
        z = data.xpos[self.sid][2]
        touched = self.touch.count(data) > 0
        if not self.lifted and z > self.rest_z + 0.02 and touched:
            self.lifted = True
            self.grip_ref = self._in_hand(model, data)
        if not self.lifted:
            off_rack = (np.linalg.norm(data.xpos[self.sid][:2] - self.rest_xy) > p.knock_threshold
                        or z < self.rest_z - p.knock_threshold)
            return Status.failure("knocked_off") if off_rack else Status.running()
        if z < self.rest_z + 0.005:
            return Status.failure("dropped")
        pos, R = self._in_hand(model, data)
        moved = np.linalg.norm(pos - self.grip_ref[0])
        turned = np.degrees(np.arccos(np.clip((np.trace(self.grip_ref[1].T @ R) - 1) / 2, -1, 1)))
        if touched and (moved > p.slip_threshold or turned > p.slip_deg):
            return Status.failure("barrel_slipped")
        if self.travel(data) >= p.success_travel * p.stroke and touched:
            return Status.success()
        return Status.running()

    def perceive(self, model, data):
        p = self.params
        s = self.body_pose(model, data, "syringe")
        front = s.pos + s.mat @ self.front
        tr = self.travel(data)
        return SceneState(
            {"syringe": s, "hand": tcp_pose(model, data)},
            {"plunger_travel": tr / p.stroke, "water_expelled_ml": tr * np.pi * p.bore**2 * 1e6,
             "front_x": float(front[0]), "front_y": float(front[1]), "front_z": float(front[2])})

    # -------------------------------------------------------------- plan
    def skill(self, scene: SceneState, hand) -> Skill:
        s = scene.objects["syringe"]
        v = scene.values
        front = np.array([v["front_x"], v["front_y"], v["front_z"]])
        yaw = yaw_of(s.mat)
        rot = top_grasp(yaw, SYRINGE_PITCH)
        heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        grasp = front - FRONT_AHEAD * heading + [0, 0, AXIS_BELOW]
        # pre-shaped ahead of the thumb, the fingers can meet the barrel first and shove the 18 g
        # syringe 9-12 mm along its rails before the thumb catches it (kinesthetic XHand seed 11);
        # the thumb pre-shaped alike (0.2) avoids that (19/20) but makes the oracle drop it in 2 of 20
        pre = np.array([0.0, 0.2, 0.2, 0.0, 0.0])
        close = np.array([1.0, 1.0, 1.0, 0.0, 0.0])
        # end to end, the thumb opposes both fingers along one axis: its force is theirs summed, or
        # the grip pushes the syringe towards the thumb until the hand's compliance takes the rest
        hold = np.array([3.0, 1.5, 1.5, 0.0, 0.0])
        press = np.array([14.0, 4.0, 4.0, 0.0, 0.0])
        return Skill([
            Phase("approach", grasp + [0, 0, 0.08], rot, closure=pre, tol=0.01),
            Phase("descend", grasp, rot, closure=pre, tol=0.004, speed=0.12),
            Phase("grasp", grasp, rot, closure=close, grip_force=hold, hold_s=0.6, tol=0.006),
            Phase("lift", grasp + [0, 0, 0.06], rot, closure=close, grip_force=hold, speed=0.08, tol=0.01,
                  hold_s=0.3),
            Phase("press", grasp + [0, 0, 0.06], rot, closure=close, grip_force=press, tol=0.01, hold_s=0.3,
                  timeout_s=8.0, done=lambda pc: pc.scene.values["plunger_travel"] >= 0.97),
            Phase("hold", grasp + [0, 0, 0.06], rot, closure=close, grip_force=press, tol=0.01, hold_s=1.0),
        ])
