"""``cap_twisting``: unscrew the cap of a bottle standing in a holder and lift it off.

Mechanism. The bottle is a free body (200 g, KineDex task appendix) with a square body, standing
in a square socket fixed to the table (a bottle holder / jig, 1.5 mm clearance): the socket's walls
take the reaction torque of the thread (a free bottle's table friction, about mu m g r = 0.03 N m,
could not) but do not hold the bottle down: pulled up (by the cap, while the thread still holds
it) it comes out and falls (``bottle_dropped``); a side push jams it in the socket at a small
tilt. The cap is a child of the bottle on a vertical hinge and slide tied as a right-hand screw
(``_screw.add_screw``: counter-clockwise seen from above raises it by the lead per turn) with the
sim cap's thread friction torque as hinge ``frictionloss`` (0.3 N m, docs/operator_model.md); closed,
it sits on a hinge limit (it cannot be tightened further). At the top of the thread
(``thread_turns`` of unscrewing) the thread lets go (``data.eq_active`` = 0) and the cap is free
to be lifted along the bottle's axis.

The torque reaches the cap only through the finger pads' friction: thumb against index and
middle on a 38 mm cap, so the grip force sets the torque that can be transmitted
(mu * sum(N) * r, about 0.38 N m at 10 + 5 + 5 N). The skill unscrews in regrasp cycles (grasp,
squeeze, turn the wrist from -50 to +50 deg about the cap's axis, open, turn back) until the
perceived thread is off, then lifts.

Success: the thread is off and the cap's lower rim is ``lift_height`` above the bottle mouth.
Failures: ``bottle_dropped`` (tilted past ``tip_deg`` or out of its holder), ``timeout``.
Randomisation: holder (and bottle) position +-3 cm in x and y around (0.53, 0), yaw +-30 deg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmark.sim.geometry import axis_angle_mat, mat_to_quat
from benchmark.sim.scene import TABLE_TOP

from ._screw import TWIST_HALF_ARC, PinchGeometry, ScrewState, add_screw, held, pinch_pose, twist_cycles
from .base import Phase, Pose, SceneState, Skill, Status, Task, TaskParams, register_task
from .common import GEOM, add_geom, add_object, set_free_pose, tilt_deg, uniform

#: the fraction of a wrist turn that turns the cap, for the number of cycles planned: a bound, not
#: an estimate (measured 34-46 deg of 100 deg, less in a cycle that slips); the operator twists
#: until the cap is seen off, and at ~4 s a cycle the bound lies beyond the give-up time
CAP_PER_WRIST_TURN = 0.2


@dataclass
class CapTwistingParams(TaskParams):
    bottle_mass: float = 0.2             # kg, partly filled water bottle (KineDex paper, task appendix)
    bottle_half: float = 0.032           # m, half width of the square body (64 mm square juice bottle, estimate)
    body_height: float = 0.10            # m, body height (estimate)
    neck_radius: float = 0.0145          # m, neck finish radius (estimate for a 38 mm closure)
    neck_height: float = 0.055           # m, shoulder + neck above the body (long-necked juice bottle, estimate)
    cap_radius: float = 0.019            # m, 38 mm closure (common juice-bottle neck finish)
    cap_height: float = 0.018            # m, cap height (estimate, 15-20 mm)
    cap_skirt: float = 0.012             # m, cap skirt below the mouth on the finish (estimate)
    cap_mass: float = 0.004              # kg, PP closure (estimate, 2-5 g)
    cap_friction: float = 1.0            # knurled cap vs skin (estimate, 0.6-1.2)
    thread_torque: float = 0.3           # N m, thread friction torque of the sim cap (docs/operator_model.md)
    thread_lead: float = 0.003           # m per turn (estimate, 2.5-3.5 mm for 28-38 mm PET finishes)
    thread_turns: float = 1.25           # turns from closed to off (estimate, 1-1.5)
    holder_clearance: float = 0.0015     # m, socket clearance per side (estimate)
    holder_height: float = 0.04          # m, socket wall height (estimate)
    lift_height: float = 0.02            # m, cap rim above the mouth for success (task definition)
    tip_deg: float = 25.0                # bottle tilt counted as tipped over (deg)
    max_duration_s: float = 60.0         # episode timeout (s)


@register_task
class CapTwisting(Task):
    name = "cap_twisting"
    Params = CapTwistingParams
    description = "unscrew a bottle cap with regrasp twists (bottle in a holder) and lift it off"

    # -------------------------------------------------------------- scene
    def build(self, spec, hand):
        p = self.params
        a = p.bottle_half
        # the holder: a square socket fixed to the table (mocap: its pose is randomised at reset)
        holder = spec.worldbody.add_body(name="bottle_holder", pos=[0.53, 0.0, TABLE_TOP], mocap=True)
        inner, t, h = a + p.holder_clearance, 0.006, p.holder_height
        for i, (x, y, hx, hy) in enumerate(((inner + t, 0, t, inner + 2 * t), (-inner - t, 0, t, inner + 2 * t),
                                            (0, inner + t, inner, t), (0, -inner - t, inner, t))):
            add_geom(holder, f"holder_wall{i}", GEOM.mjGEOM_BOX, (hx, hy, h / 2), (0.35, 0.35, 0.38, 1),
                     pos=(x, y, h / 2))
        # the bottle: square body, shoulder, neck; mass in the body
        b = add_object(spec, "bottle", (0.53, 0.0, TABLE_TOP))
        hb = p.body_height
        add_geom(b, "bottle_body", GEOM.mjGEOM_BOX, (a, a, hb / 2), (0.55, 0.75, 0.9, 0.9), mass=p.bottle_mass * 0.9,
                 pos=(0, 0, hb / 2))
        sh = 0.015
        add_geom(b, "bottle_shoulder", GEOM.mjGEOM_CYLINDER, (0.024, sh / 2), (0.55, 0.75, 0.9, 0.9),
                 mass=p.bottle_mass * 0.07, pos=(0, 0, hb + sh / 2))
        nh = p.neck_height - sh
        add_geom(b, "bottle_neck", GEOM.mjGEOM_CYLINDER, (p.neck_radius, nh / 2), (0.55, 0.75, 0.9, 0.9),
                 mass=p.bottle_mass * 0.03, pos=(0, 0, hb + sh + nh / 2))
        self.mouth_z = hb + p.neck_height            # in the bottle frame
        # the cap on its thread
        cap = b.add_body(name="cap", pos=[0, 0, self.mouth_z])
        zc = (p.cap_height / 2) - p.cap_skirt
        add_geom(cap, "cap", GEOM.mjGEOM_CYLINDER, (p.cap_radius, p.cap_height / 2), (0.9, 0.25, 0.2, 1),
                 mass=p.cap_mass, pos=(0, 0, zc), friction=(p.cap_friction, 0.005, 0.0001))
        add_geom(cap, "cap_mark", GEOM.mjGEOM_BOX, (0.008, 0.002, 0.0005), (1, 1, 1, 1),
                 pos=(0.008, 0, zc + p.cap_height / 2), collide=False)
        self.cap_centre = zc                         # cap centre in the cap frame
        self.joints = add_screw(spec, cap, "cap", p.thread_lead, p.thread_torque,
                                hinge_range=(0.0, 2 * np.pi * p.thread_turns + 50.0), slide_range=(0.0, 0.3))

    def bind(self, model):
        self.screw = ScrewState(model, self.joints)
        self.bottle_id = model.body("bottle").id
        self.cap_id = model.body("cap").id
        self.holder_mocap = int(model.body_mocapid[model.body("bottle_holder").id])
        self.end_angle = 2 * np.pi * self.params.thread_turns

    def reset(self, model, data, rng):
        xy = uniform(rng, (0.50, -0.04), (0.56, 0.04))
        yaw = rng.uniform(-np.pi / 6, np.pi / 6)
        data.mocap_pos[self.holder_mocap] = (*xy, TABLE_TOP)
        data.mocap_quat[self.holder_mocap] = mat_to_quat(axis_angle_mat((0, 0, 1), yaw))
        set_free_pose(model, data, "bottle", (*xy, TABLE_TOP + 0.0005), yaw=yaw)
        data.qpos[self.screw.hinge_q] = 0.0
        data.qpos[self.screw.slide_q] = 0.0
        data.eq_active[self.screw.eq] = 1
        self.released = False
        self.holder_xy = np.array(xy)

    def substep(self, model, data):
        if not self.released and data.qpos[self.screw.hinge_q] >= self.end_angle:
            data.eq_active[self.screw.eq] = 0          # the thread runs out: the cap is free to come off
            self.released = True

    # -------------------------------------------------------------- evaluation
    def cap_lift(self, data) -> float:
        """Height of the cap's lower rim above the bottle mouth (m, along the bottle axis)."""
        return self.screw.rise(data) - self.params.cap_skirt

    def bottle_dropped(self, data) -> bool:
        tilt = tilt_deg(data.xmat[self.bottle_id].reshape(3, 3))
        base = data.xpos[self.bottle_id]
        out = (np.linalg.norm(base[:2] - self.holder_xy) > self.params.bottle_half
               or base[2] - TABLE_TOP > self.params.holder_height)
        return tilt > self.params.tip_deg or out

    def status(self, model, data, t):
        if self.bottle_dropped(data):
            return Status.failure("bottle_dropped")
        if self.released and self.cap_lift(data) >= self.params.lift_height:
            return Status.success()
        return Status.running()

    def perceive(self, model, data):
        cap = self.body_pose(model, data, "cap")
        cap_centre = cap.pos + cap.mat[:, 2] * self.cap_centre
        return SceneState(
            {"bottle": self.body_pose(model, data, "bottle"), "cap": Pose(cap_centre, cap.quat),
             "hand": Pose(data.site_xpos[model.site("tcp").id].copy(),
                          mat_to_quat(data.site_xmat[model.site("tcp").id].reshape(3, 3)))},
            {"cap_angle": self.screw.angle(data), "cap_lift": self.cap_lift(data),
             "cap_free": float(not self.screw.engaged(data)),
             "thread_turns": self.params.thread_turns})

    # -------------------------------------------------------------- plan
    def skill(self, scene: SceneState, hand) -> Skill:
        cap = scene.objects["cap"].pos                       # on the axis, at the cap's mid-height
        geo = PinchGeometry()
        # counter-clockwise (seen from above) unscrews: turn the hand's heading through the
        # forearm's functional arc, -50 to +50 deg
        yaw_from, yaw_to = -TWIST_HALF_ARC, TWIST_HALF_ARC
        remaining = 2 * np.pi * scene.values["thread_turns"] - scene.values["cap_angle"]
        # she twists until the cap comes loose, not a counted number of times (the cycles left over
        # are skipped once it is off): lifting a cap still on its thread pulls the bottle out
        n = int(np.ceil(remaining / (CAP_PER_WRIST_TURN * (yaw_to - yaw_from)))) + 3
        close = np.array([1.0, 1.0, 1.0, 0.0, 0.0])
        grip = np.array([10.0, 5.0, 5.0, 0.0, 0.0])
        release = np.array([0.3, 0.45, 0.45, 0.0, 0.0])

        end = 2 * np.pi * scene.values["thread_turns"]

        def off(s: SceneState) -> bool:
            """The cap has been turned through the thread's turns (seen: it rose and came loose)."""
            return s.values["cap_angle"] >= end or s.values["cap_free"] > 0.5

        g_pos, g_rot = pinch_pose(cap, yaw_from, geo)
        e_pos, e_rot = pinch_pose(cap, yaw_to, geo)
        phases = [
            Phase("approach", g_pos + [0, 0, 0.10], g_rot, tol=0.01),
            Phase("descend", g_pos, g_rot, tol=0.005, speed=0.12),
        ]
        phases += twist_cycles(n, lambda s: s.objects["cap"].pos, geo, lambda s: yaw_from, yaw_to, close, grip,
                               release, off, scene)
        phases += [
            Phase("regrasp", e_pos, e_rot, closure=close, grip_force=grip, tol=0.006, hold_s=0.3,
                  skip_if=lambda p: held(p)),
            Phase("lift", e_pos + [0, 0, 0.06], e_rot, closure=close, grip_force=grip, speed=0.08,
                  tol=0.008, hold_s=1.0),
        ]
        return Skill(phases)
