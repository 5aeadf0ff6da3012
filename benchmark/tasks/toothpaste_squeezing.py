"""``toothpaste_squeezing``: flip the tube's cap open with the thumb, pick the tube up and squeeze
paste onto a toothbrush.

Mechanism.
- The tube is a free body (flattened body + cap base + nozzle) lying on edge in a holder (a
  rest with a front stop at the shoulder and side walls at the crimped end).
- The flip cap's lid is a child body on a vertical hinge at one side of the cap's end face, with
  a thumb tab on the other side. A snap fit holds it shut: a joint equality (stiff ``solref``)
  that lets go once the torque it carries exceeds ``cap_snap_torque`` (read from the
  constraint's own force, ``efc_force``, at the control rate), after which the hinge's living
  spring (stiffness towards ~150 deg open) swings the lid open. The torque comes only from the
  thumb's contact on the tab, so the thumb has to *push*: ~3 N at the 3.2 cm tab.
- Paste: the squeeze is half the sum of the normal forces the hand's contacts exert on the tube
  body (a native contact sensor, tube body vs the hand, read as a slice of ``sensordata``). Above
  ``squeeze_threshold`` (8 N grip, docs/operator_model.md, range 5-20) and with the lid open, paste
  flows at ``flow_gain * (squeeze - threshold)`` (a Bingham-plastic paste: no flow below the yield
  pressure, flow growing with the excess). The flow is delivered as pre-allocated paste blobs
  (free spheres parked out of sight with gravity compensated), released one by one at the
  nozzle with the nozzle's velocity plus the extrusion speed; they fall, land and stay (high
  sliding and rolling friction) wherever they fall.
- The toothbrush is a fixture on the table; paste blobs resting on its bristle block count.

Randomisation: holder (and tube) x 0.44-0.48 m, y -0.07..-0.03 m, yaw +-15 deg; toothbrush head
12 cm to the tube's left and 3.5 cm ahead of its shoulder, +-1.5 cm in x and y, handle pointing
away (+y) +-20 deg.

Skill: hand along the tube, pitched so the opened thumb sweeps forward beside the cap; close the
thumb with a force target until the snap lets go; then pinch the tube across its flats at its
middle (gently: pre-shape and close in small guarded steps, holding below the threshold), lift,
bring the nozzle 2 cm over the bristles, squeeze above the threshold while drawing a strip
along the head.

Success: the lid is open and at least ``blobs_needed`` blobs rest on the bristles. Failures:
``dropped`` (the tube fell out of the hand after the lift), ``cap_closed_timeout`` (time ran out
with the lid still shut), ``no_paste`` (time ran out with the lid open but too little paste on
the brush).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from benchmark.sim.contact import FORCE, FOUND, REDUCE_MAXFORCE, ContactReader, add_contact_sensor
from benchmark.sim.geometry import axis_angle_mat, mat_to_quat
from benchmark.sim.scene import TABLE_TOP
from benchmark.sim.world import CONTROL_HZ

from ._reach import HandReach
from ._tools import (
    box_between,
    fixture,
    gentle_grasp,
    hold_closure,
    place_fixture,
    tcp_for_object,
    tcp_pose,
)
from .base import Percept, Phase, SceneState, Skill, Status, Task, TaskParams, register_task
from .common import GEOM, add_geom, add_object, free_qpos_adr, top_grasp, uniform, yaw_of

ALONG_X = mat_to_quat(axis_angle_mat((0, 1, 0), np.pi / 2))
N_BLOBS = 14                 # pre-allocated paste blobs
LATCH_SOLREF = (0.004, 1.0)
LATCH_SOLIMP = (0.99, 0.999, 0.0001, 0.5, 2.0)

#: cap opening: the hand pitched (fingers down) so that the opened thumb sweeps horizontally
#: forward ~1 cm below the tcp; the thumb passes beside the cap and catches the tab
OPEN_PITCH = np.radians(40.0)
#: a level pinch on a 20-40 mm part (same geometry as the screw tasks' ``PinchGeometry``)
PINCH_PITCH, PINCH_AHEAD, PINCH_BELOW = np.radians(35.0), 0.008, 0.010


@dataclass
class ToothpasteSqueezingParams(TaskParams):
    squeeze_threshold: float = 8.0       # N, grip needed to extrude (docs/operator_model.md, 5-20)
    flow_gain: float = 0.1               # ml/s per N above the threshold (estimate, 0.05-0.2)
    cap_snap_torque: float = 0.1         # N m, snap-fit release torque (estimate: ~3 N on the tab, 2-5 N)
    hinge_spring: float = 0.004          # N m/rad, living hinge towards open (estimate)
    tube_mass: float = 0.10              # kg, a 75 ml tube, part used (estimate)
    tube_half: tuple = (0.06, 0.011, 0.020)   # m, flattened body half sizes: length, thickness, width
    cap_radius: float = 0.012            # m, flip cap (estimate)
    friction: float = 0.8                # PE/laminate tube vs skin (estimate, 0.5-1)
    holder_height: float = 0.02          # m, the tube rests on edge this high (estimate)
    blob_radius: float = 0.003           # m, paste blob (0.11 ml)
    extrude_speed: float = 0.05          # m/s, paste leaving the nozzle (estimate)
    blobs_needed: int = 5                # blobs on the bristles for success (0.57 ml, "pea to strip", estimate)
    open_deg: float = 60.0               # lid angle counted as open (deg)
    max_duration_s: float = 45.0         # episode timeout (s)


@register_task
class ToothpasteSqueezing(Task):
    name = "toothpaste_squeezing"
    Params = ToothpasteSqueezingParams
    description = "thumb-flip a toothpaste cap open, pick the tube up and squeeze paste onto a brush (8 N)"

    # -------------------------------------------------------------- scene
    def build(self, spec, hand):
        self.hand = hand
        p = self.params
        L, t, w = p.tube_half
        rc = p.cap_radius
        fr = (p.friction, 0.005, 0.0001)
        # tube frame: origin at the shoulder on the axis, +x towards the nozzle, +z across the width
        tube = add_object(spec, "tube", (0.45, -0.05, 0.1))
        add_geom(tube, "tube_body", GEOM.mjGEOM_BOX, (L, t, w), (0.92, 0.92, 0.95, 1), mass=p.tube_mass * 0.95,
                 pos=(-L, 0, 0), friction=fr)
        add_geom(tube, "tube_stripe", GEOM.mjGEOM_BOX, (L * 0.8, t + 0.0002, w * 0.3), (0.2, 0.45, 0.85, 1),
                 pos=(-L, 0, 0), collide=False)
        cap_len = 0.010
        add_geom(tube, "cap_base", GEOM.mjGEOM_CYLINDER, (rc, cap_len / 2), (0.2, 0.45, 0.85, 1),
                 mass=p.tube_mass * 0.03, pos=(cap_len / 2, 0, 0), quat=ALONG_X, friction=fr)
        add_geom(tube, "nozzle", GEOM.mjGEOM_CYLINDER, (0.003, 0.0025), (0.2, 0.45, 0.85, 1),
                 mass=p.tube_mass * 0.02, pos=(cap_len + 0.0025, 0, 0), quat=ALONG_X)
        self.exit = np.array([cap_len + 0.005 + p.blob_radius + 0.001, 0.0, 0.0])
        # the lid: hinge at the cap's -y edge, tab on the +y side
        lid = tube.add_body(name="lid", pos=[cap_len, -rc, 0])
        self.tab_lever = 2 * rc + 0.008
        j = lid.add_joint(name="lid_hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                          range=[-2.7, 0.0], limited=mujoco.mjtLimited.mjLIMITED_TRUE)
        j.armature = 2e-5
        j.stiffness = [p.hinge_spring, 0, 0] if hasattr(j.stiffness, "__len__") else p.hinge_spring
        j.springref = -2.6
        j.damping = [2e-4, 0, 0] if hasattr(j.damping, "__len__") else 2e-4
        add_geom(lid, "lid", GEOM.mjGEOM_CYLINDER, (rc, 0.0035), (0.2, 0.45, 0.85, 1), mass=0.002,
                 pos=(0.0035, rc, 0), quat=ALONG_X, friction=fr)
        add_geom(lid, "lid_tab", GEOM.mjGEOM_BOX, (0.002, 0.004, 0.006), (0.15, 0.35, 0.75, 1), mass=0.0003,
                 pos=(0.005, 2 * rc + 0.004, 0), friction=fr)
        eq = spec.add_equality(name="lid_latch", type=mujoco.mjtEq.mjEQ_JOINT, name1="lid_hinge")
        eq.data = np.zeros(len(eq.data))
        eq.solref = list(LATCH_SOLREF)
        eq.solimp = list(LATCH_SOLIMP)
        # the holder: a rest under the body's edge, a stop at the shoulder, low walls (2 mm clear) at the crimp end
        h = p.holder_height
        holder = fixture(spec, "tube_holder")
        grey = (0.35, 0.37, 0.4, 1)
        box_between(holder, "holder_rest", (-2 * L, -t + 0.002, 0), (-0.005, t - 0.002, h), grey)
        box_between(holder, "holder_stop", (0.0005, -t + 0.002, 0), (0.0065, t - 0.002, h + w - rc - 0.001), grey)
        for i, s in enumerate((-1, 1)):
            box_between(holder, f"holder_wall{i}", (-2 * L, s * (t + 0.002), 0), (-2 * L + 0.03, s * (t + 0.006),
                        h + 0.012), grey)
        # the toothbrush: head with a bristle block, handle along its +x
        brush = fixture(spec, "brush")
        box_between(brush, "brush_head", (-0.016, -0.0065, 0), (0.016, 0.0065, 0.006), (0.9, 0.9, 0.92, 1))
        box_between(brush, "brush_handle", (0.016, -0.005, 0), (0.15, 0.005, 0.008), (0.9, 0.9, 0.92, 1))
        self.bristle_half = np.array([0.013, 0.0055, 0.005])
        self.bristle_top = 0.006 + 2 * self.bristle_half[2]
        box_between(brush, "bristles", (-0.013, -0.0055, 0.006), (0.013, 0.0055, self.bristle_top),
                    (0.3, 0.7, 0.9, 1), friction=(1.2, 0.02, 0.005), condim=6)
        # paste blobs, parked out of sight, gravity compensated until released
        self.blob_names = []
        for i in range(N_BLOBS):
            b = spec.worldbody.add_body(name=f"paste{i}", pos=[-0.6 - 0.015 * i, 0.6, -0.3], gravcomp=1.0)
            b.add_freejoint(name=f"paste{i}_free")
            add_geom(b, f"paste{i}", GEOM.mjGEOM_SPHERE, (p.blob_radius,), (0.95, 0.95, 1.0, 1),
                     mass=1.3e3 * 4 / 3 * np.pi * p.blob_radius**3, friction=(1.5, 0.02, 0.005), condim=6,
                     solref=[0.01, 1.0])
            self.blob_names.append(b.name)
        # squeeze: the hand's contacts on the tube body (not the lid)
        add_contact_sensor(spec, "tube_squeeze", "tube", hand.palm_body, num=16, reduce=REDUCE_MAXFORCE,
                        data=FOUND | FORCE, obj_kind="body")
        add_contact_sensor(spec, "tube_hand", "tube", hand.palm_body, num=1)
        self.rest_z = h + w

    def bind(self, model):
        self.tid = model.body("tube").id
        self.tube_q = free_qpos_adr(model, "tube")
        self.lid_q = int(model.jnt_qposadr[model.joint("lid_hinge").id])
        self.latch = int(model.equality("lid_latch").id)
        self.squeeze_sensor = ContactReader(model, "tube_squeeze")
        self.touch = ContactReader(model, "tube_hand")
        self.blob_ids = np.array([model.body(n).id for n in self.blob_names])
        self.blob_q = np.array([free_qpos_adr(model, n) for n in self.blob_names])
        self.blob_v = np.array([model.jnt_dofadr[model.body(n).jntadr[0]] for n in self.blob_names])
        self.park = model.body_pos[self.blob_ids].copy()
        self.brush_id = model.body("brush").id
        self.blob_volume = 4 / 3 * np.pi * self.params.blob_radius**3 * 1e6     # ml
        self._v6 = np.zeros(6)
        self.reach = HandReach.of(model, self.hand, n=81)

    def reset(self, model, data, rng):
        xy = uniform(rng, (0.44, -0.07), (0.48, -0.03))
        yaw = rng.uniform(-np.radians(15), np.radians(15))
        place_fixture(model, data, "tube_holder", (*xy, TABLE_TOP), yaw)
        a = self.tube_q
        data.qpos[a:a + 3] = (*xy, TABLE_TOP + self.rest_z + 0.0003)
        data.qpos[a + 3:a + 7] = mat_to_quat(axis_angle_mat((0, 0, 1), yaw))
        data.qpos[self.lid_q] = 0.0
        data.eq_active[self.latch] = 1
        R = axis_angle_mat((0, 0, 1), yaw)
        front = np.array([*xy, 0]) + R @ np.array([0.035, 0.12, 0.0])
        bxy = front[:2] + uniform(rng, (-0.015, -0.015), (0.015, 0.015))
        byaw = np.pi / 2 + rng.uniform(-np.radians(20), np.radians(20))
        place_fixture(model, data, "brush", (*bxy, TABLE_TOP), byaw)
        model.body_gravcomp[self.blob_ids] = 1.0
        for q, v, pk in zip(self.blob_q, self.blob_v, self.park):
            data.qpos[q:q + 3] = pk
            data.qpos[q + 3:q + 7] = (1, 0, 0, 0)
            data.qvel[v:v + 6] = 0.0
        self.released = 0
        self.volume = 0.0                 # ml extruded but not yet released as a blob
        self.extruded_ml = 0.0
        self.squeeze = 0.0
        self.lifted = False

    # -------------------------------------------------------------- mechanism (100 Hz)
    def latch_torque(self, data) -> float:
        n = data.nefc
        if n == 0 or not data.eq_active[self.latch]:
            return 0.0
        rows = np.flatnonzero((data.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
                              & (data.efc_id[:n] == self.latch))
        return float(np.abs(data.efc_force[rows]).sum()) if rows.size else 0.0

    def lid_angle_deg(self, data) -> float:
        return float(-np.degrees(data.qpos[self.lid_q]))

    def lid_open(self, data) -> bool:
        return self.lid_angle_deg(data) >= self.params.open_deg

    def substep(self, model, data):
        if data.eq_active[self.latch] and self.latch_torque(data) > self.params.cap_snap_torque:
            data.eq_active[self.latch] = 0                  # the snap fit lets go
        self.squeeze = 0.5 * float(self.squeeze_sensor.normals(data).sum())
        p = self.params
        excess = self.squeeze - p.squeeze_threshold
        if excess <= 0.0 or self.released >= N_BLOBS or not self.lid_open(data):
            return
        dml = p.flow_gain * excess / CONTROL_HZ
        self.volume += dml
        self.extruded_ml += dml
        while self.volume >= self.blob_volume and self.released < N_BLOBS:
            self.volume -= self.blob_volume
            self._release(model, data)

    def _release(self, model, data):
        i = self.released
        self.released += 1
        R = data.xmat[self.tid].reshape(3, 3)
        at = data.xpos[self.tid] + R @ self.exit
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, self.tid, self._v6, 0)
        w, v = self._v6[:3], self._v6[3:]
        vel = v + np.cross(w, at - data.xpos[self.tid]) + self.params.extrude_speed * R[:, 0]
        q, dv = self.blob_q[i], self.blob_v[i]
        data.qpos[q:q + 3] = at
        data.qvel[dv:dv + 3] = vel
        data.qvel[dv + 3:dv + 6] = 0.0
        model.body_gravcomp[self.blob_ids[i]] = 0.0

    # -------------------------------------------------------------- evaluation
    def blobs_on_brush(self, data) -> int:
        n = self.released
        if n == 0:
            return 0
        Rb = data.xmat[self.brush_id].reshape(3, 3)
        local = (data.xpos[self.blob_ids[:n]] - data.xpos[self.brush_id]) @ Rb
        r = self.params.blob_radius
        hx, hy, _ = self.bristle_half
        on = ((np.abs(local[:, 0]) <= hx + r) & (np.abs(local[:, 1]) <= hy + r)
              & (local[:, 2] >= self.bristle_top - 0.002) & (local[:, 2] <= self.bristle_top + 0.015))
        still = np.array([np.linalg.norm(data.qvel[v:v + 3]) < 0.05 for v in self.blob_v[:n]])
        return int(np.sum(on & still))

    def status(self, model, data, t):
        z = data.xpos[self.tid][2] - TABLE_TOP
        touched = self.touch.count(data) > 0
        if not self.lifted and touched and z > self.rest_z + 0.02:
            self.lifted = True
        if self.lifted and not touched and z < self.rest_z + 0.005:
            return Status.failure("dropped")
        if self.lid_open(data) and self.blobs_on_brush(data) >= self.params.blobs_needed:
            return Status.success()
        return Status.running()

    def timeout_reason(self, model, data):
        return "no_paste" if self.lid_open(data) else "cap_closed_timeout"

    def perceive(self, model, data):
        return SceneState(
            {"tube": self.body_pose(model, data, "tube"), "brush": self.body_pose(model, data, "brush"),
             "holder": self.body_pose(model, data, "tube_holder"), "hand": tcp_pose(model, data)},
            {"lid_angle_deg": self.lid_angle_deg(data), "cap_open": float(self.lid_open(data)),
             "squeeze": self.squeeze, "paste_ml": self.extruded_ml, "blobs_out": float(self.released),
             "blobs_on_brush": float(self.blobs_on_brush(data)), "blobs_needed": float(self.params.blobs_needed),
             "bristle_top": self.bristle_top, "nozzle_exit": float(self.exit[0]),
             "cap_radius": self.params.cap_radius, "tube_width": self.params.tube_half[2]})

    # -------------------------------------------------------------- plan
    def skill(self, scene: SceneState, hand) -> Skill:
        tube = scene.objects["tube"]
        v = scene.values
        rc = v["cap_radius"]
        Rt = tube.mat
        yaw = yaw_of(Rt)

        def at(local):
            return tube.pos + Rt @ np.asarray(local, dtype=float)

        # 1) cap: hand along the tube, thumb beside the cap on its +y side, ~1.5 cm behind the tab
        open_rot = top_grasp(yaw, OPEN_PITCH)
        tab_back = 0.010 + 0.003                            # tab's rear face, tube frame x
        open_pos = at((tab_back + 0.035, rc + 0.0105 - 0.006, 0.012))
        thumb = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
        push = np.array([10.0, 0.0, 0.0, 0.0, 0.0])

        def cap_open(pc: Percept) -> bool:
            return pc.scene.values["cap_open"] > 0.5

        # 2) pinch across the tube's thickness at its middle (the centre of mass: no moment to
        #    turn it in the fingers), at its mid-height
        pyaw = yaw + np.pi / 2
        pinch_rot = top_grasp(pyaw, PINCH_PITCH)
        heading = np.array([np.cos(pyaw), np.sin(pyaw), 0.0])
        grasp = at((-self.params.tube_half[0], 0.0, 0.0)) - PINCH_AHEAD * heading + [0, 0, PINCH_BELOW]
        close = np.array([1.0, 1.0, 1.0, 0.0, 0.0])
        hold = np.array([2.0, 1.0, 1.0, 0.0, 0.0])
        half_t = self.params.tube_half[1]

        def faces(pts):         # signed distance to the tube's flat faces (pads come from either side)
            return np.abs((pts - tube.pos) @ Rt[:, 1]) - half_t
        contact = self.reach.contact_closure(grasp, pinch_rot, faces, interpolate=False)
        held = hold_closure(close, contact)
        squeeze = np.array([14.0, 7.0, 7.0, 0.0, 0.0])
        exit_local = np.array([v["nozzle_exit"], 0.0, 0.0])

        def nozzle_over(height: float, strip: bool = False):
            """tcp pose putting the nozzle exit ``height`` above the bristles (keeping the tube's
            perceived orientation in the hand); while squeezing the nozzle draws a strip along
            the head, one blob diameter per blob out."""
            def f(s: SceneState):
                b, tb, h = s.objects["brush"], s.objects["tube"], s.objects["hand"]
                along = 0.0
                if strip:
                    along = np.clip(-0.009 + 0.004 * s.values["blobs_out"], -0.009, 0.011)
                goal_exit = b.pos + b.mat @ np.array([along, 0.0, s.values["bristle_top"] + height])
                R = tb.mat
                return tcp_for_object(h, tb, goal_exit - R @ exit_local, R)
            return f

        def enough(pc: Percept) -> bool:
            return pc.scene.values["blobs_on_brush"] >= pc.scene.values["blobs_needed"]

        return Skill([
            Phase("approach_cap", open_pos + [0, 0, 0.08], open_rot, tol=0.01),
            Phase("descend_cap", open_pos, open_rot, tol=0.004, speed=0.1),
            Phase("flip_cap", open_pos, open_rot, closure=thumb, grip_force=push, tol=0.006, timeout_s=4.0,
                  hold_s=0.2, done=cap_open),
            Phase("retract", open_pos + [0, 0, 0.06], open_rot, tol=0.01, speed=0.1),
            Phase("approach_tube", grasp + [0, 0, 0.08], pinch_rot, tol=0.01),
            Phase("descend_tube", grasp, pinch_rot, tol=0.004, speed=0.1),
            *gentle_grasp(grasp, pinch_rot, held, hold, contact, hold_s=0.6, tol=0.006),
            Phase("lift", grasp + [0, 0, 0.05], pinch_rot, closure=held, grip_force=hold, speed=0.08, tol=0.01,
                  hold_s=0.2),
            Phase("carry", grasp, pinch_rot, closure=held, grip_force=hold, speed=0.12, tol=0.008,
                  update=nozzle_over(0.04)),
            Phase("lower", grasp, pinch_rot, closure=held, grip_force=hold, speed=0.05, tol=0.004, hold_s=0.3,
                  update=nozzle_over(0.02)),
            Phase("squeeze", grasp, pinch_rot, closure=close, grip_force=squeeze, speed=0.02, tol=0.01,
                  hold_s=0.5, timeout_s=8.0, update=nozzle_over(0.02, strip=True), done=enough),
            Phase("relax", grasp, pinch_rot, closure=held, grip_force=hold, speed=0.02, tol=0.01, hold_s=1.5,
                  update=nozzle_over(0.02, strip=True)),
        ])
