"""``cup_picking``: pick up a light paper cup (~10 g) without crushing it and set it down upright
in a marked target zone.

Mechanism. The cup is a base disc plus a ring of ``n_staves`` wall panels, each on a radial
slide joint held by a spring: the wall is compliant (``wall_stiffness`` per panel, so a squeeze
dents it by millimetres before it buckles). Every control tick (100 Hz) the total normal force
that the hand exerts on the cup (sum over the hand-cup contacts, MuJoCo's native contact sensor
between the cup's and the hand's subtrees) is compared with the buckling force; once it has
stayed above it for ``crush_hold_s`` without a break the cup is crushed for good (latched): the
panels' springs drop to the post-buckling stiffness, so the pressed panels cave in under the
fingers and the cup visibly folds. The grip therefore has to stay gentle, yet hold ~10 g by
friction.

Why a held load, not one tick above ``crush_force``. Buckling is the loss of stability of the
wall under the load it carries elastically, i.e. once it has deflected to it. A compliant wall
takes about one first-mode period to get there: under a step load its deflection peaks after
half a period and settles within a few. Before that, the contact force of a finger that meets
the wall is mostly the wall's inertial reaction, not a load on its spring. Measured on the
teleop attempts that the one-tick criterion crushed before any squeeze (Inspire, seeds 0-2, 4,
5, at mujoco's 2 ms steps): contact-onset peaks of 4.3-7.6 N (seeds 1, 2, 4 back under 3 N
within 6-10 ms), while the panels' spring load (stiffness x dent, summed) stayed under 1.2 N.
The hold is one period of the wall's first mode: the simulated panel (its paper mass plus the
slide armature against ``wall_stiffness``) has 2 pi sqrt((0.85 mass / n_staves + wall_armature)
/ wall_stiffness) = 17 ms; a real 7-8 oz paper wall ovalling as a thin ring (n = 2; 0.35 mm
board, E ~ 4 GPa, 750 kg/m3, radius 31 mm) ~100 Hz, 10 ms [EST]. Rounded up to the 100 Hz check:
0.02 s. A squeeze held above 3 N for 20 ms crushes the cup; a single-tick spike does not. (A
genuinely applied force held for a few ms would already dent a real wall: the criterion reads a
contact force as a load on the wall only when it lasts a wall period. An energy criterion, the
panels' strain energy, would read the wall's own response, but the summed contact normal also
carries loads that do not squeeze the wall, e.g. on the rim; the force threshold keeps the
documented 3 N total squeeze.) The criterion is a pure function of the force history:
:func:`benchmark.tasks.common.overload_held`, shared with ``egg_picking``'s crack check.

Success: the intact cup stands upright (tilt < ``upright_deg``) inside the target disc, released
and settled. Failures: ``cup_crushed``, ``dropped`` (left the hand in the air), ``tipped``,
``misplaced`` (set down upright outside the zone), ``timeout``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from benchmark.sim.contact import REDUCE_MAXFORCE, ContactReader, add_contact_sensor
from benchmark.sim.scene import OBJ_CONTYPE, ROBOT_CONTYPE, TABLE_TOP

from ._pick_place import (
    PickPlacePlan,
    PlaceStatus,
    cone_sdf,
    pick_place_skill,
    sample_pick_place,
)
from ._reach import hand_reach
from .base import Pose, SceneState, Skill, Status, Task, TaskParams, register_task
from .common import GEOM, add_geom, add_marker, add_object, overload_held, overloaded, set_free_pose, top_grasp

#: the index pad meets the cup wall at least this far below the rim (m, skill geometry)
RIM_CLEAR = 0.009
GRASP_TOL = 0.003     # m, the seen grasp error she accepts before closing (skill(): the pinch's window)


@dataclass
class CupPickingParams(TaskParams):
    # -- the cup (a 7-8 oz single-wall paper cup)
    mass: float = 0.010             # kg, light paper cup (~10 g, task brief; 6-12 g for 7-9 oz cups)
    bottom_radius: float = 0.027    # m, estimate for a 7-8 oz cup (bottom 52-56 mm)
    top_radius: float = 0.035       # m, rim 70 mm, estimate
    height: float = 0.080           # m, estimate (78-90 mm)
    n_staves: int = 12              # wall panels (discretisation, not a physical parameter)
    wall_thickness: float = 0.003   # m, collision thickness of a panel (the paper is ~0.3 mm)
    crush_force: float = 3.0        # N, total lateral squeeze that buckles the cup: 3 N (2-5) [EST],
    #                                 docs/operator_model.md (test method GB/T 27590-2022, no limit value
    #                                 found); read as the sum of the normal forces of all hand contacts
    crush_hold_s: float = 0.02      # s, how long the squeeze must stay above crush_force to buckle the
    #                                 wall: one first-mode period of the wall, 0.02 s (0.01-0.03) [EST]:
    #                                 the simulated panel 17 ms, a paper wall as a thin ring (n = 2) ~10 ms,
    #                                 rounded up to the 100 Hz check (module docstring)
    wall_stiffness: float = 500.0   # N/m, radial stiffness of one intact panel, estimate (200-800:
    #                                 a squeeze near the buckling force dents the wall a few mm)
    crushed_stiffness: float = 30.0  # N/m, what is left after buckling (folded paper), estimate (10-50)
    wall_damping: float = 0.5       # N s/m, panel damping, estimate (paper is lossy)
    wall_armature: float = 0.003    # kg, panel slide armature: numerical stabiliser for the light panels
    friction: float = 0.5           # paper on wood, estimate (0.4-0.6); the pads use their own 1.0
    # -- the task
    zone_radius: float = 0.04       # m, target disc; success when the cup axis is inside it
    upright_deg: float = 15.0       # deg
    lift_detect: float = 0.02       # m
    drop_height: float = 0.02       # m
    fallen_deg: float = 60.0        # deg
    release_s: float = 0.5          # s
    start_lo: tuple = (0.48, 0.04)  # m, cup start box (x, |y|), the side is drawn at random
    start_hi: tuple = (0.56, 0.12)
    goal_lo: tuple = (0.46, -0.06)  # m, target box
    goal_hi: tuple = (0.58, 0.06)
    dist_range: tuple = (0.06, 0.15)  # m, start-target distance
    max_duration_s: float = 30.0


@register_task
class CupPicking(Task):
    name = "cup_picking"
    Params = CupPickingParams
    description = "pick a paper cup up without crushing it and set it down in the target zone"
    axisymmetric = ("cup",)

    # ------------------------------------------------------------------ scene
    def build(self, spec, hand):
        p = self.params
        self.hand = hand
        cup = add_object(spec, "cup", (0.5, 0.0, TABLE_TOP))
        paper = (0.95, 0.95, 0.92, 1.0)
        fric = (p.friction, 0.005, 0.0001)
        base_mass = 0.15 * p.mass
        add_geom(cup, "cup_base", GEOM.mjGEOM_CYLINDER, (p.bottom_radius, 0.001), paper, mass=base_mass,
                 pos=(0, 0, 0.001), friction=fric)
        n = p.n_staves
        alpha = np.arctan2(p.top_radius - p.bottom_radius, p.height)        # wall taper
        slant = np.hypot(p.height, p.top_radius - p.bottom_radius)
        r_mid = 0.5 * (p.top_radius + p.bottom_radius)
        t = p.wall_thickness
        half_w = r_mid * np.tan(np.pi / n)
        centre = (r_mid - 0.5 * t * np.cos(alpha), 0.0, 0.5 * p.height + 0.5 * t * np.sin(alpha))
        qa = [np.cos(alpha / 2), 0.0, np.sin(alpha / 2), 0.0]
        for i in range(n):
            th = 2 * np.pi * i / n
            b = cup.add_body(name=f"cup_wall{i}", pos=[0, 0, 0], quat=[np.cos(th / 2), 0, 0, np.sin(th / 2)])
            j = b.add_joint(name=f"cup_wall{i}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
            j.stiffness = [p.wall_stiffness, 0, 0]
            j.damping = [p.wall_damping, 0, 0]
            j.armature = p.wall_armature
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            j.range = [-0.8 * p.bottom_radius, 0.002]
            g = add_geom(b, f"cup_wall{i}", GEOM.mjGEOM_BOX, (0.5 * t, half_w * 1.02, 0.5 * slant),
                         paper if i % 3 else (0.85, 0.3, 0.25, 1.0), mass=(p.mass - base_mass) / n, pos=centre,
                         quat=qa, friction=fric)
            # the panels touch the hand, the table and other objects, not each other
            g.contype, g.conaffinity = OBJ_CONTYPE, ROBOT_CONTYPE
        add_marker(spec, "cup_zone", (0.5, 0.1), p.zone_radius)
        add_contact_sensor(spec, "cup_hand", "cup", hand.palm_body, num=12, reduce=REDUCE_MAXFORCE)

    def bind(self, model):
        p = self.params
        self.bid = model.body("cup").id
        self.zone_gid = model.geom("cup_zone").id
        self.wall_jids = np.array([model.joint(f"cup_wall{i}").id for i in range(p.n_staves)])
        self.wall_qadr = model.jnt_qposadr[self.wall_jids]
        self.wall_dadr = model.jnt_dofadr[self.wall_jids]
        self.squeeze = ContactReader(model, "cup_hand")
        self.check = PlaceStatus(model, "cup", "cup_hand", self.hand, zone_radius=p.zone_radius,
                                 upright_deg=p.upright_deg, lift_detect=p.lift_detect, drop_height=p.drop_height,
                                 fallen_deg=p.fallen_deg, release_s=p.release_s)
        self.reach = hand_reach(model, self.hand)
        self.model = model

    def reset(self, model, data, rng):
        p = self.params
        side = rng.choice([-1.0, 1.0])
        a, b = sample_pick_place(rng, np.array(p.start_lo), np.array(p.start_hi), np.array(p.goal_lo),
                                 np.array(p.goal_hi), *p.dist_range)
        start = np.array([a[0], -side * a[1]])
        goal = np.array([b[0], -side * b[1]])
        set_free_pose(model, data, "cup", (*start, TABLE_TOP), yaw=rng.uniform(-np.pi, np.pi))
        data.qpos[self.wall_qadr] = 0.0
        data.qvel[self.wall_dadr] = 0.0
        model.jnt_stiffness[self.wall_jids] = p.wall_stiffness
        model.geom_pos[self.zone_gid][:2] = goal
        self.goal = np.array([*goal, TABLE_TOP])
        self.check.reset(self.goal, rest_z=TABLE_TOP, start_z=TABLE_TOP)
        self.crushed = False
        self.peak_squeeze = 0.0
        self.squeeze_held_s = 0.0       # how long the squeeze has been above crush_force (s)
        self._t_check = float(data.time)

    def crush(self, model) -> None:
        """Buckle the cup (latched): the walls lose their stiffness."""
        self.crushed = True
        model.jnt_stiffness[self.wall_jids] = self.params.crushed_stiffness

    def substep(self, model, data):
        self.check.substep(data)
        dt, self._t_check = float(data.time) - self._t_check, float(data.time)
        if not self.crushed:
            p = self.params
            f = self.squeeze.total(data)
            self.peak_squeeze = max(self.peak_squeeze, f)
            self.squeeze_held_s = overload_held(self.squeeze_held_s, f, p.crush_force, dt)
            if overloaded(self.squeeze_held_s, p.crush_hold_s):
                self.crush(model)

    def squeeze_force(self, data) -> float:
        """Total normal force of the hand on the cup now (N)."""
        return self.squeeze.total(data)

    def dent(self, data) -> float:
        """Deepest inward displacement of a wall panel (m, >= 0)."""
        return float(max(0.0, -np.min(data.qpos[self.wall_qadr])))

    # ------------------------------------------------------------------ evaluation
    def status(self, model, data, t):
        if self.crushed:
            return Status.failure("cup_crushed")
        return self.check.status(model, data, t)

    # ------------------------------------------------------------------ perception and plan
    def perceive(self, model, data):
        p = self.params
        return SceneState({"cup": self.body_pose(model, data, "cup"),
                           "zone": Pose(self.goal.copy(), np.array([1.0, 0, 0, 0]))},
                          {"cup_bottom_radius": p.bottom_radius, "cup_top_radius": p.top_radius,
                           "cup_height": p.height, "zone_radius": p.zone_radius,
                           "cup_dent": self.dent(data)})    # the wall's bend, visible to an observer

    def skill(self, scene: SceneState, hand) -> Skill:
        v = scene.values
        base = scene.objects["cup"].pos
        goal = scene.objects["zone"].pos
        # Pinch thumb against index across the cup, the grasp centre 5.5 cm up (the opened thumb
        # hangs ~5 cm below it: it clears the table) and 1.2 cm behind the axis. The hand comes
        # down 3 cm behind the cup and slides in level, so that the opened thumb passes behind
        # the rim. The hand is pitched (fingers down) just enough for the index pad to meet the
        # wall at least ``RIM_CLEAR`` below the rim, found from the hand's own kinematics: higher,
        # the pad would press on the rim's edge and push the cup out of the pinch; more pitch
        # than needed lays the finger's distal link onto the rim.
        grasp = base + np.array([-0.012, 0.0, 0.055])
        sdf = cone_sdf(base, base[2], v["cup_bottom_radius"], base[2] + v["cup_height"], v["cup_top_radius"])
        rim = base[2] + v["cup_height"]
        for pitch in np.arange(0.0, 0.301, 0.025):
            rot = top_grasp(0.0, pitch)
            contact = self.reach.contact_closure(grasp, rot, sdf)
            if self.reach.pad_point(1, contact[1], grasp, rot)[2] <= rim - RIM_CLEAR:
                break
        # Grip force from the physics: weight 0.010 kg * 9.81 = 0.098 N held by friction on two
        # opposed pads (mu = 1.0) needs only 0.05 N per side; a safety factor of 3 gives 0.15 N.
        # The grip is set instead by sensing: the operator must keep feeling the contact (the
        # runner's contact threshold is 0.4 N; a grip that sags below it reads as "not touching"
        # and the finger closes further), so 0.5 N per side, 1 N in total: a third of the 3 N
        # buckling force, leaving room for the closing transient. Two fingers only: each extra
        # finger adds at least its contact threshold to the squeeze.
        force = np.array([0.5, 0.5, 0.0, 0.0, 0.0])
        close = np.array([1.0, 1.0, 0.0, 0.0, 0.0])
        # How close to the grasp point the hand must come before she closes: the pinch's height
        # window is about +-5 mm (the opened thumb clears the table by ~5 mm; above, the index pad
        # nears the rim), so she accepts at most GRASP_TOL of seen error, leaving the rest of the
        # window to her misjudgement and to the arm settling after she judged it (the generic 6 mm
        # let the hand close 5-6 mm off: kinesthetic Inspire seeds 5, 6 pinched at the rim and
        # dropped the cup, seed 12 closed with the thumb on the table and buckled it).
        return pick_place_skill(PickPlacePlan(
            obj="cup", obj_pos=base, grasp=grasp, yaw=0.0, pitch=pitch, place=goal, close=close, force=force,
            contact=contact, close_margin=0.06, close_step=0.0125, approach_back=0.03, lift=0.06, carry_clear=0.05,
            place_clear=0.01, place_press=0.003, retreat=0.08, grasp_tol=GRASP_TOL))
