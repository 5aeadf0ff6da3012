"""Builds the MuJoCo world with MjSpec: table, Panda + hand from the shared URDF, fingertip pads
with contact sensors, cameras, lights, then the task's objects and any scene hooks.

Collision filtering: robot geoms have contype 2 / conaffinity 1, world and object geoms
contype 1 / conaffinity 3, so the robot never collides with itself but touches everything else.
Visual-only bodies (e.g. the kinesthetic operator's arms) use contype = conaffinity = 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .contact import FORCE, FOUND, NORMAL, POS, REDUCE_MAXFORCE, TANGENT, add_contact_sensor
from .geometry import look_at_xyaxes, xyaxes_quat
from .robots import FINGERS, HandSpec, panda, urdf_path
from .tactile import SLOTS

ROBOT_CONTYPE, ROBOT_CONAFF = 2, 1
OBJ_CONTYPE, OBJ_CONAFF = 1, 3
TABLE_TOP = 0.0

#: Arm joint servo stiffness (N m / rad) and damping ratio: a stiff joint impedance, as the
#: Franka's joint impedance controller uses (estimates within its documented range).
ARM_KP = (2000.0, 2000.0, 1500.0, 1500.0, 600.0, 400.0, 200.0)
ARM_DAMPRATIO = 1.0
HAND_KV_RATIO = 0.03      # finger servo damping (N m s / rad) per unit stiffness
PAD_FRICTION = (1.0, 0.02, 0.0001)   # fingertip pads: sliding (SceneConfig.pad_friction), torsional (m), rolling (m)
PAD_CONDIM = 4                       # with torsional friction: a pinched part resists turning
PAD_SOLREF = (0.004, 1.0)            # stiff silicone skin: ~1 mm indentation at grasp forces
NOSLIP_HOLDS = 5                     # no-slip iterations that hold a pinch (SceneConfig)
FRONT_EYE, FRONT_TARGET = (1.35, 0.0, 0.80), (0.50, 0.0, 0.25)


@dataclass
class SceneConfig:
    """``noslip_iterations``: MuJoCo's no-slip post-solve on the friction dimensions (0: off, the
    default; ``NOSLIP_HOLDS`` iterations hold dry friction). MuJoCo's contacts are soft: with the
    main solver alone a friction force below its limit still lets the surfaces creep, at a speed
    proportional to the load (a peg pinched by two pads under a twentieth of their torsional
    friction turns 0.36 deg in 2 s, with 5 no-slip iterations 0.008 deg,
    ``tests/benchmark/test_friction.py``). In peg_insertion (XHand) the creep turned a peg 40 deg
    against three pads in a 2.7 s lift and carry (seed 1, peg 1; 4 deg with the post-solve), and it
    slid out in the seat. The post-solve is off by default because every outcome in docs/ was
    measured without it, it costs ~40 % more per physics step (peg scene, 103 vs 143 us), and
    released pegs then wedge in their holes where the creep let them settle (XHand peg seeds 0-9,
    with the relaxed release: 8/10 with it and 7/10 without; 8 vs 1 ``not_done`` retries, 1 vs 3
    ``slipped``).
    """

    timestep: float = 0.002
    table_friction: float = 0.8
    pad_friction: float = 1.0
    noslip_iterations: int = 0
    hooks: list[Callable[[mujoco.MjSpec, HandSpec], None]] = field(default_factory=list)


def set_solver(opt, cfg: SceneConfig) -> None:
    """The solver options every scene uses (``spec.option`` or ``model.opt``)."""
    opt.timestep = cfg.timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = 10.0
    opt.iterations = 50
    opt.noslip_iterations = cfg.noslip_iterations


def _color(spec_geom, rgba):
    spec_geom.rgba = np.asarray(rgba, dtype=float)


def build_spec(hand: HandSpec, task=None, cfg: SceneConfig | None = None) -> mujoco.MjSpec:
    cfg = cfg or SceneConfig()
    spec = mujoco.MjSpec.from_file(str(urdf_path(hand.name)))
    spec.modelname = f"kinedex_{hand.name}_{task.name if task else 'empty'}"
    # the URDF asks MuJoCo to discard visual-only geoms; scene markers and the operator's bodies
    # are visual-only by design, so keep them (the URDF itself has no visual elements)
    spec.compiler.discardvisual = False
    set_solver(spec.option, cfg)
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480
    spec.visual.quality.shadowsize = 0
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.stat.center = [0.45, 0, 0.2]
    spec.stat.extent = 1.0

    _robot(spec, hand, cfg.pad_friction)
    _world(spec, cfg)
    if task is not None:
        task.build(spec, hand)
    for hook in cfg.hooks:
        hook(spec, hand)
    return spec


def _world(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    wb = spec.worldbody
    floor = wb.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1], pos=[0, 0, -0.75])
    _color(floor, (0.35, 0.37, 0.40, 1))
    table = wb.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.5, 0.65, 0.02],
                        pos=[0.55, 0, TABLE_TOP - 0.02])
    _color(table, (0.55, 0.45, 0.35, 1))
    table.friction = [cfg.table_friction, 0.005, 0.0001]
    for g in (floor, table):
        g.contype, g.conaffinity = OBJ_CONTYPE, OBJ_CONAFF
    wb.add_light(name="sun", pos=[0.6, 0.3, 1.8], dir=[-0.1, -0.1, -1], diffuse=[0.55, 0.55, 0.55],
                 castshadow=False)
    x, y = look_at_xyaxes(FRONT_EYE, FRONT_TARGET)
    wb.add_camera(name="front", pos=list(FRONT_EYE), quat=list(xyaxes_quat(x, y)), fovy=55)


def _robot(spec: mujoco.MjSpec, hand: HandSpec, pad_mu: float = PAD_FRICTION[0]) -> None:
    arm_bodies = {f"panda_link{i}" for i in range(8)} | {"panda_flange", hand.palm_body}
    for body in spec.bodies:
        if body.name in arm_bodies:
            body.gravcomp = 1.0
    for g in spec.geoms:
        g.contype, g.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFF
        g.condim = 3
        name = g.parent.name
        if name.startswith("panda_"):
            _color(g, (0.92, 0.92, 0.92, 1) if name[-1] in "1357" else (0.25, 0.25, 0.27, 1))
        else:
            _color(g, (0.18, 0.18, 0.2, 1) if "palm" in name else (0.75, 0.75, 0.78, 1))
            g.friction = [1.0, 0.01, 0.0001]
    for j in spec.joints:
        if j.name.startswith("panda_joint"):
            j.armature = 0.1
            j.damping = [1.0, 0, 0] if hasattr(j.damping, "__len__") else 1.0
        else:
            j.armature = 0.001
            j.damping = [0.02, 0, 0] if hasattr(j.damping, "__len__") else 0.02
    for eq in spec.equalities:   # URDF mimic -> joint coupling: make it stiff
        eq.solref = [0.005, 1.0]
        eq.solimp = [0.95, 0.99, 0.001, 0.5, 2.0]

    for i, name in enumerate(panda.JOINT_NAMES):
        a = spec.add_actuator(name=f"{name}_act", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_position(kp=ARM_KP[i], dampratio=ARM_DAMPRATIO)
        a.ctrlrange = [panda.LOWER[i], panda.UPPER[i]]
        a.forcerange = [-panda.EFFORT[i], panda.EFFORT[i]]
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    for act in hand.actuators:
        a = spec.add_actuator(name=act.name, target=act.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_position(kp=act.kp, kv=act.kp * HAND_KV_RATIO)
        a.ctrlrange = [act.lower, act.upper]
        a.forcerange = [-1.5, 1.5]
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE

    palm = spec.body(hand.palm_body)
    tcp = np.array(hand.tcp_offset)
    palm.add_site(name="tcp", pos=list(tcp), size=[0.006, 0, 0], rgba=[1, 0, 0, 0.0])
    # wrist camera: on the little-finger side of the palm, looking across at the grasp centre
    eye = np.array([-0.03, 0.10, 0.0])
    x, y = look_at_xyaxes(eye, tcp + [0.0, 0, 0.04], up=(-1.0, 0.0, 0.0))
    palm.add_camera(name="wrist", pos=list(eye), quat=list(xyaxes_quat(x, y)), fovy=75)

    hx, hy, hz = hand.pad_size
    for finger, body_name, off, ang in zip(FINGERS, hand.tip_bodies, hand.pad_offset, hand.pad_angle):
        body = spec.body(body_name)
        # tilt about the link's y axis: the pad's +x (normal) turns towards the link's +z (tip)
        quat = [np.cos(-ang / 2), 0.0, np.sin(-ang / 2), 0.0]
        normal = np.array([np.cos(ang), 0.0, np.sin(ang)])
        pad = body.add_geom(name=f"pad_{finger}", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz],
                            pos=list(off), quat=quat, rgba=[0.1, 0.1, 0.12, 1])
        pad.contype, pad.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFF
        pad.friction, pad.condim, pad.priority = [pad_mu, *PAD_FRICTION[1:]], PAD_CONDIM, 1
        pad.solref = list(PAD_SOLREF)
        body.add_site(name=f"pad_{finger}", pos=list(np.asarray(off) + hx * normal), quat=quat, size=[0.002, 0, 0])
        add_contact_sensor(spec, f"contact_{finger}", f"pad_{finger}", obj_kind="geom", num=SLOTS,
                           reduce=REDUCE_MAXFORCE, data=FOUND | FORCE | POS | NORMAL | TANGENT)


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    model = spec.compile()
    model.vis.quality.offsamples = 0
    return model
