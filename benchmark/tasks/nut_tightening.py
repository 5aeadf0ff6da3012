"""``nut_tightening``: screw an M20 nut down a vertical bolt until it sits tight on its seat.

Mechanism. A threaded stud stands in a spacer sleeve clamped to the table. The nut is a child of
the stud on a vertical hinge and slide tied as a right-hand screw (``_screw.add_screw``): turning
it clockwise seen from above (tightening) lowers it by the pitch per turn. The stud does not
collide with the nut (the thread is the joint coupling); the nut's face does collide with the
seat ring, whose contact sensor measures the clamp.

Thread friction is the hinge's dry friction: the free-running torque plus the torque-tension
term of a loaded thread, ``frictionloss = T_run + (K d - P / 2 pi) F`` with ``F`` the thread's
axial load (the screw equality's constraint force, read in ``substep``) and ``K`` the nut factor:
pushing the nut down loads the flanks, so the press the operator needs to seat it makes it
harder to turn. The seat is a hinge limit at the angle where the face meets the ring (a
joint-equality thread is too soft in rotation to be stopped by a contact, see ``_screw``).

Preload. A hinge limit stops the turn but, unlike a real thread, turns none of the torque against
it into tension: the washer's contact sees only what the hand presses. A nut turned against its
seat stretches the bolt: ``T = T_run + K d F`` (VDI 2230, with the free-running torque as its
prevailing torque; ``K`` the nut factor, ``d`` the nominal diameter) gives the clamp ``F`` of the
torque ``T`` against the seat. ``clamp`` is the washer's contact force plus ``(T - T_run) / (K d)``,
``T`` read from the thread's and the seat's constraint forces at that instant
(``ScrewState.stop_torque``). The preload is read, not applied: as a force on the nut it would
reach the seat's hinge limit through the thread's helix and raise the torque it is computed from
(measured: a runaway to 100-200 N from 0.06 N m).

Seated (success), read from simulated forces: the nut's face is within ``seat_tol`` of the ring,
clamped onto it with at least ``seat_force`` (``clamp``) while being turned against the seat with
at least ``seat_torque`` (``stop_torque``), all three for ``seat_hold_s``. Turning brings the nut
down and, against the seat, clamps it (with ``K d`` = 4 mm, 5 N of clamp takes 0.02 N m beyond
the running torque); pressing alone does not move it (the loaded thread is self-locking). Failures:
``nut_dropped`` (unscrewed past the end of the stud: it comes off), ``timeout``.
Randomisation: post position +-3 cm in x and y around (0.53, 0), the nut's flats at any angle,
start 1.25-1.75 turns above the seat.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmark.sim.contact import REDUCE_NETFORCE, ContactReader, add_contact_sensor
from benchmark.sim.geometry import axis_angle_mat, mat_to_quat
from benchmark.sim.scene import TABLE_TOP

from ._screw import TWIST_HALF_ARC, PinchGeometry, ScrewState, add_screw, held, pinch_pose, twist_cycles
from .base import Phase, Pose, SceneState, Skill, Status, Task, TaskParams, register_task
from .common import GEOM, add_geom, uniform, yaw_of

STEEL = (0.62, 0.63, 0.66, 1.0)
#: steel face on steel ring: a contact as stiff as the thread coupling, so that a push on the
#: seated nut goes into the seat rather than into the coupling's compliance
SEAT_SOLREF = (0.004, 1.0)
SEAT_SOLIMP = (0.99, 0.9999, 0.0001, 0.5, 2.0)


@dataclass
class NutTighteningParams(TaskParams):
    nut_af: float = 0.030                # m, width across flats, ISO 4032 M20
    nut_height: float = 0.018            # m, ISO 4032 M20 (m max 18 mm)
    nut_mass: float = 0.062              # kg, steel M20 hex nut (ISO 4032 weight tables, ~62 g)
    nut_friction: float = 1.0            # steel flats vs fingertip pad (estimate, 0.6-1.2); pads are 1.0
    pitch: float = 0.0025                # m, ISO metric coarse thread M20 x 2.5
    bolt_radius: float = 0.010           # m, M20
    start_turns: tuple = (1.25, 1.75)    # turns above the seat at the start: started by hand (estimate)
    run_torque: float = 0.05             # N m, free-running thread torque of a clean nut (estimate, 0.02-0.1)
    nut_factor: float = 0.2              # K in T = K d F, dry steel (Shigley's / VDI 2230 typical 0.2)
    underhead_mu: float = 0.15           # friction nut face / washer (steel, estimate 0.1-0.2)
    washer_radius: float = 0.0135        # m, the seat: a spacer sleeve's end face (27 mm OD, estimate; slimmer
    #                                      than the nut so that the fingertips pinching the nut clear it)
    washer_thickness: float = 0.003      # m, seat ring thickness (estimate)
    post_radius: float = 0.0135          # m, the spacer sleeve the stud stands in (estimate)
    post_height: float = 0.06            # m, raises the nut to a reachable grasp height (task fixture)
    protrusion: float = 0.003            # m, bolt end above a seated nut (estimate: 1-2 threads)
    seat_tol: float = 0.001              # m, nut face above the washer still counted as seated (task definition)
    seat_force: float = 5.0              # N, press of the face on the ring counted as seated (estimate)
    seat_torque: float = 0.01            # N m, tightening torque against the seat beyond friction (estimate)
    seat_hold_s: float = 0.2             # s, all seat conditions held this long
    max_duration_s: float = 50.0         # episode timeout (s)


@register_task
class NutTightening(Task):
    name = "nut_tightening"
    Params = NutTighteningParams
    hands = ("xhand", "inspire")
    description = "screw a nut clockwise down a vertical bolt with regrasp twists until it is seated"

    # -------------------------------------------------------------- scene
    def build(self, spec, hand):
        p = self.params
        post = spec.worldbody.add_body(name="nut_post", pos=[0.53, 0.0, TABLE_TOP], mocap=True)
        add_geom(post, "nut_post", GEOM.mjGEOM_CYLINDER, (p.post_radius, p.post_height / 2), (0.3, 0.3, 0.33, 1),
                 pos=(0, 0, p.post_height / 2))
        self.seat_z = p.post_height + p.washer_thickness       # washer top in the post frame
        bolt_len = p.washer_thickness + p.nut_height + p.protrusion
        add_geom(post, "bolt", GEOM.mjGEOM_CYLINDER, (p.bolt_radius, bolt_len / 2), STEEL,
                 pos=(0, 0, p.post_height + bolt_len / 2))
        self.bolt_top = bolt_len - p.washer_thickness           # bolt end above the washer top
        # the seat ring is its own (mocap) body: as a body welded to the post, the nut's parent, its
        # contacts with the nut would be filtered out (parent-child filter)
        washer = spec.worldbody.add_body(name="washer", pos=[0.53, 0.0, TABLE_TOP + p.post_height], mocap=True)
        self.washer_geom = add_geom(washer, "washer", GEOM.mjGEOM_CYLINDER, (p.washer_radius, p.washer_thickness / 2),
                                    STEEL, pos=(0, 0, p.washer_thickness / 2), condim=6,
                                    friction=(p.underhead_mu, p.underhead_mu * 0.75 * p.washer_radius, 0.0001),
                                    solref=list(SEAT_SOLREF), solimp=list(SEAT_SOLIMP))
        # the nut: its frame at the washer top, slide = height of its face above the washer
        nut = post.add_body(name="nut", pos=[0, 0, self.seat_z])
        half_side = p.nut_af / (2 * np.sqrt(3))
        for i in range(3):        # three boxes at 0, 60, 120 deg make the hexagonal prism
            q = mat_to_quat(axis_angle_mat((0, 0, 1), i * np.pi / 3))
            add_geom(nut, f"nut{i}", GEOM.mjGEOM_BOX, (p.nut_af / 2, half_side, p.nut_height / 2), STEEL,
                     mass=p.nut_mass / 3, pos=(0, 0, p.nut_height / 2), quat=q,
                     friction=(p.nut_friction, 0.005, 0.0001))
        add_geom(nut, "nut_mark", GEOM.mjGEOM_BOX, (0.006, 0.0015, 0.0004), (0.9, 0.2, 0.2, 1),
                 pos=(0.005, 0, p.nut_height), collide=False)
        # right-hand thread: the hinge turns about -z (clockwise seen from above) and lowers the nut
        self.joints = add_screw(spec, nut, "nut", -p.pitch, p.run_torque, hinge_sign=-1.0,
                                hinge_range=(-2 * np.pi * (self.bolt_top / p.pitch + 2), 0.0),
                                slide_range=(-0.004, self.bolt_top + 2 * p.pitch))
        add_contact_sensor(spec, "washer_clamp", "washer", "nut", obj_kind="geom", ref_kind="body",
                           reduce=REDUCE_NETFORCE)

    def bind(self, model):
        self.screw = ScrewState(model, self.joints)
        self.nut_id = model.body("nut").id
        self.post_mocap = int(model.body_mocapid[model.body("nut_post").id])
        self.washer_mocap = int(model.body_mocapid[model.body("washer").id])
        self.clamp_sensor = ContactReader(model, "washer_clamp")
        self.kd = self.params.nut_factor * 2 * self.params.bolt_radius      # K d of T = K d F (m)
        self.mu_len = self.kd - self.params.pitch / (2 * np.pi)

    def reset(self, model, data, rng):
        p = self.params
        xy = uniform(rng, (0.50, -0.04), (0.56, 0.04))
        data.mocap_pos[self.post_mocap] = (*xy, TABLE_TOP)
        data.mocap_quat[self.post_mocap] = mat_to_quat(axis_angle_mat((0, 0, 1), rng.uniform(-np.pi, np.pi)))
        data.mocap_pos[self.washer_mocap] = (*xy, TABLE_TOP + p.post_height)
        turns = rng.uniform(*p.start_turns)
        data.qpos[self.screw.slide_q] = turns * p.pitch
        data.qpos[self.screw.hinge_q] = -2 * np.pi * turns       # slide = -(P / 2 pi) hinge
        data.eq_active[self.screw.eq] = 1
        model.dof_frictionloss[self.screw.hinge_v] = p.run_torque
        self.dropped = False
        self.seated = False
        self.seat_since = -1.0

    def substep(self, model, data):
        if self.dropped:
            return
        if data.qpos[self.screw.slide_q] > self.bolt_top:
            data.eq_active[self.screw.eq] = 0           # off the end of the bolt
            self.dropped = True
            return
        # thread friction of the loaded thread: free running plus the torque-tension term
        load = self.screw.axial_load(data)
        model.dof_frictionloss[self.screw.hinge_v] = self.params.run_torque + self.mu_len * load
        p = self.params
        if self.seated:
            return
        at_seat = self.face_height(data) <= p.seat_tol
        torque = self.screw.stop_torque(data) if at_seat else 0.0      # read once: clamp and torque
        if at_seat and torque >= p.seat_torque and self.contact_clamp(data) + self._preload(torque) >= p.seat_force:
            if self.seat_since < 0:
                self.seat_since = data.time
            self.seated = data.time - self.seat_since >= p.seat_hold_s - 1e-9
        else:
            self.seat_since = -1.0

    # -------------------------------------------------------------- evaluation
    def face_height(self, data) -> float:
        """Height of the nut's face above the washer (m)."""
        return self.screw.rise(data)

    def clamp(self, data) -> float:
        """Clamp of the nut on its seat (N): the washer's contact force plus the preload
        ``(T - T_run) / (K d)`` of the torque ``T`` turning the nut against the seat (module docstring)."""
        return self.contact_clamp(data) + self._preload(self.screw.stop_torque(data))

    def contact_clamp(self, data) -> float:
        """Contact force between washer and nut (N): what presses the face onto the ring."""
        return float(np.linalg.norm(self.clamp_sensor.net_force(data)))

    def _preload(self, torque: float) -> float:
        """Bolt tension of the torque ``T`` (N m) against the seat (N), ``(T - T_run) / (K d)``."""
        return max(0.0, torque - self.params.run_torque) / self.kd

    def status(self, model, data, t):
        if self.dropped:
            return Status.failure("nut_dropped")
        if self.seated:
            return Status.success()
        return Status.running()

    def perceive(self, model, data):
        nut = self.body_pose(model, data, "nut")
        centre = nut.pos + nut.mat[:, 2] * (self.params.nut_height / 2)
        tcp = model.site("tcp").id
        return SceneState(
            {"nut": Pose(centre, nut.quat), "bolt": self.body_pose(model, data, "nut_post"),
             "hand": Pose(data.site_xpos[tcp].copy(), mat_to_quat(data.site_xmat[tcp].reshape(3, 3)))},
            {"nut_height": self.face_height(data), "nut_turns_left": self.face_height(data) / self.params.pitch,
             "nut_seated": float(self.seated)})

    # -------------------------------------------------------------- plan
    def skill(self, scene: SceneState, hand) -> Skill:
        nut = scene.objects["nut"].pos
        geo = PinchGeometry()
        # clockwise (seen from above) tightens: through the forearm's functional arc, from a heading
        # near +50 deg to -50 deg. The pads go on two opposite flats: the grasp heading is the flat
        # normal nearest to +50 deg (20-80 deg: a turn of 70-130 deg)
        yaw_to = -TWIST_HALF_ARC

        def yaw_from(s: SceneState) -> float:
            flat = yaw_of(s.objects["nut"].mat)
            return flat + np.round((TWIST_HALF_ARC - flat) / (np.pi / 3)) * (np.pi / 3)

        n = int(np.ceil(2 * np.pi * scene.values["nut_turns_left"] / (0.6 * 2 * TWIST_HALF_ARC))) + 4
        close = np.array([1.0, 1.0, 1.0, 0.0, 0.0])
        grip = np.array([8.0, 4.0, 4.0, 0.0, 0.0])
        release = np.array([0.3, 0.45, 0.45, 0.0, 0.0])

        def seated(s: SceneState) -> bool:
            return s.values["nut_seated"] > 0.5

        g_pos, g_rot = pinch_pose(nut, yaw_from(scene), geo)
        phases = [
            Phase("approach", g_pos + [0, 0, 0.10], g_rot, tol=0.01),
            Phase("descend", g_pos, g_rot, tol=0.005, speed=0.12),
        ]
        phases += twist_cycles(n, lambda s: s.objects["nut"].pos, geo, yaw_from, yaw_to, close, grip, release,
                               seated, scene, press=0.0015)
        phases += [Phase("let_go", *pinch_pose(nut, yaw_to, geo), closure=release, tol=0.01,
                         skip_if=lambda p: not held(p))]
        return Skill(phases)
