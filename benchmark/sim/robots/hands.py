"""The two dexterous hands, as data: kinematics (-> URDF) and control (-> MjSpec actuators).

Hand frame (``<hand>_palm``): origin at the mounting flange, +z along the fingers, +x out of the
palm (the side the fingers curl to), +y towards the little finger. Every flexion joint turns about
its link's +y axis, so positive angles curl the finger towards +x.

``xhand`` — XHand1-like (Robotera): 12 active joints (thumb 3, index 3 incl. abduction, middle,
ring, little 2 each), 1.1 kg, 191 mm long (datasheet); link lengths are estimates from photos.
``inspire`` — Inspire RH56-like: 12 joints, 6 linear actuators (little, ring, middle, index
flexion; thumb pitch; thumb yaw); distal joints are coupled to their proximal joint (the URDF
``mimic`` multipliers follow the public Inspire URDF's linkage, rounded), 0.54 kg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .urdf import Geom, Joint, Link, box_inertia

FINGERS = ("thumb", "index", "middle", "ring", "pinky")
D2R = np.pi / 180


@dataclass(frozen=True)
class Actuator:
    name: str
    joint: str          # driven joint
    kp: float           # N m / rad, position servo stiffness
    lower: float
    upper: float


@dataclass(frozen=True)
class HandSpec:
    """Kinematics and control of one hand.

    ``joint_names``: the 12 hand joints (observation ``hand_qpos`` order).
    ``actuators``: position servos; the action's hand part has ``len(actuators)`` entries.
    ``couplings``: (joint, source joint, multiplier, offset): q_joint = k * q_source + offset.
    ``tip_bodies``: distal link of each finger, thumb first (``FINGERS`` order).
    ``force_dofs``: per finger, (base, tip) actuator indices that force-informed control offsets
    by ``K_base * f`` and ``K_tip * f``; base may equal tip for single-actuator fingers.
    ``open_ctrl`` / ``close_ctrl``: actuator targets of the open hand and of the closed pinch (the
    pads meet at ``tcp_offset``), the two ends of the grasp synergy.
    """

    name: str
    palm_body: str
    joint_names: tuple[str, ...]
    actuators: tuple[Actuator, ...]
    couplings: tuple[tuple[str, str, float, float], ...]
    tip_bodies: tuple[str, ...]
    pad_offset: tuple[tuple[float, float, float], ...]   # pad centre in the tip body frame
    pad_size: tuple[float, float, float]                 # half sizes: (thickness, width, length)
    force_dofs: tuple[tuple[int, int], ...]
    open_ctrl: tuple[float, ...]
    close_ctrl: tuple[float, ...]
    mass: float
    #: per finger, the pad's tilt (rad) about the tip link's y axis from the palmar face towards
    #: the tip: the thumb's pad wraps onto its tip so that it opposes the fingers in a pinch
    pad_angle: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    tcp_offset: tuple[float, float, float] = (0.08, -0.02, 0.12)   # grasp centre in the palm frame
    actuator_finger: tuple[int, ...] = ()                # finger index (FINGERS) of each actuator
    mount_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)   # palm in the flange frame (URDF rpy)
    #: a plugin hand's own URDF files (arm + hand, and the hand alone for placo); "" for the built-ins,
    #: whose files ``python -m benchmark.sim.robots`` generates into benchmark/assets
    urdf: str = ""
    hand_urdf: str = ""

    @property
    def n_act(self) -> int:
        return len(self.actuators)

    # -- the action layout, known here alone: [tcp position 3 | rotation vector 3 | hand actuator
    #    targets n_act | fingertip normal forces 5 (FINGERS order)]
    @property
    def action_dim(self) -> int:
        """6 EE pose + hand actuators + 5 fingertip normal forces."""
        return 6 + self.n_act + len(FINGERS)

    @property
    def hand_slice(self) -> slice:
        return slice(6, 6 + self.n_act)

    @property
    def force_slice(self) -> slice:
        return slice(6 + self.n_act, self.action_dim)

    def split_action(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(position (3,), rotation vector (3,), hand targets (n_act,), forces (5,)) of an action (..., A)."""
        return a[..., :3], a[..., 3:6], a[..., self.hand_slice], a[..., self.force_slice]

    def join_action(self, pos, rotvec, hand, forces) -> np.ndarray:
        """The action (..., A) of its parts (the inverse of :meth:`split_action`)."""
        return np.concatenate([np.asarray(x, dtype=np.float64) for x in (pos, rotvec, hand, forces)], axis=-1)

    def action_bounds(self, reach_m: float = 1.5, max_force_n: float = 30.0) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of the action space: tcp within ``reach_m`` of the base, rotation vector
        components in [-pi, pi], the actuators' ranges, forces in [0, ``max_force_n``]."""
        lo = self.join_action([-reach_m] * 3, [-np.pi] * 3, [a.lower for a in self.actuators], [0.0] * len(FINGERS))
        hi = self.join_action([reach_m] * 3, [np.pi] * 3, [a.upper for a in self.actuators],
                              [max_force_n] * len(FINGERS))
        return lo, hi

    @property
    def urdf_name(self) -> str:
        return f"{self.name}.urdf"


def _tip_pad(radius: float, thickness: float, length: float, angle: float) -> tuple[float, float, float]:
    """Centre of a pad tilted by ``angle`` around the rounded end of a link of half-width ``radius``."""
    r = radius + thickness
    return (r * np.cos(angle), 0.0, length - radius + r * np.sin(angle))


def _finger_links(prefix: str, name: str, base_xyz, base_rpy, segs, joints_spec, mass_per_link,
                  radius, parent: str):
    """A serial finger. ``segs``: link lengths; ``joints_spec``: per joint (suffix, axis, lo, hi, mimic)."""
    links, joints = [], []
    prev = parent
    xyz, rpy = base_xyz, base_rpy
    n = len(joints_spec)
    for i, (suffix, axis, lo, hi, mimic) in enumerate(joints_spec):
        lname = f"{prefix}{name}_{suffix}_link"
        length = segs[i]
        geoms = []
        if length > 0:
            geoms.append(Geom("box", (2 * radius, 2 * radius * 0.95, length), (0, 0, length / 2)))
        m = mass_per_link if length > 0 else 0.004
        inertia = box_inertia(m, (2 * radius, 2 * radius, max(length, 0.01)))
        links.append(Link(lname, m, (0, 0, length / 2), inertia, geoms))
        jname = f"{prefix}{name}_{suffix}"
        joints.append(Joint(jname, prev, lname, "revolute", xyz, rpy, axis, lo, hi, effort=2.0,
                            velocity=6.0, mimic=(f"{prefix}{mimic[0]}", mimic[1], mimic[2]) if mimic else None))
        prev = lname
        xyz, rpy = (0, 0, length), (0, 0, 0)
        if i == n - 1:
            tip = f"{prefix}{name}_tip"
            links.append(Link(tip))
            joints.append(Joint(f"{tip}_joint", lname, tip, "fixed", (0, 0, length)))
    return links, joints


def _palm(prefix: str, size, mass):
    geoms = [Geom("box", size, (0, 0, 0.02 + size[2] / 2)), Geom("cylinder", (0.035, 0.02), (0, 0, 0.01))]
    return Link(f"{prefix}palm", mass, (0, 0, 0.02 + size[2] / 2), box_inertia(mass, size), geoms)


#: The hand sits on a 90-degree wrist bracket: with the flange pointing down (the Panda's home), the
#: palm faces down and the fingers point forward, away from the robot, so grasps from above use the
#: Panda's comfortable top-down postures and turning the hand about the vertical is joint 7.
MOUNT_RPY = (3 * np.pi / 4, -np.pi / 2, 0.0)
THUMB_BASE = (0.022, -0.03, 0.045)
THUMB_TILT = 15 * D2R


def _thumb_frame(yaw_joint: Joint) -> Joint:
    """Give the thumb's yaw joint a child frame whose +z runs along the thumb (lateral, tilted up by
    THUMB_TILT at yaw 0) and whose +y (the flexion axis) is the palm's -x: after ~90 deg of yaw the
    thumb points out of the palm and flexes towards the fingers, pad facing them."""
    s, c = np.sin(THUMB_TILT), np.cos(THUMB_TILT)
    R = np.array([[0.0, -1.0, 0.0], [s, 0.0, -c], [c, 0.0, s]])    # columns: x_l, y_l, z_l in the palm
    # URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll); the yaw joint axis must stay the palm z: express it
    roll = np.arctan2(R[2, 1], R[2, 2])
    pitch = -np.arcsin(R[2, 0])
    yaw = np.arctan2(R[1, 0], R[0, 0])
    axis = R.T @ np.array([0.0, 0.0, 1.0])
    return Joint(yaw_joint.name, yaw_joint.parent, yaw_joint.child, "revolute", yaw_joint.xyz,
                 (roll, pitch, yaw), tuple(axis), yaw_joint.lower, yaw_joint.upper, 2.0, 6.0)


# ---------------------------------------------------------------------------------------------- xhand
_X = "xhand_"
_XFLEX = (0, 1, 0)


def xhand_description():
    palm_size = (0.03, 0.09, 0.10)
    links, joints = [_palm(_X, palm_size, 0.78)], []
    top = 0.02 + palm_size[2]
    # thumb: yaw about palm z at the lower front of the palm, then a metacarpal and two flexions
    fl, fj = _finger_links(_X, "thumb", THUMB_BASE, (0, 0, 0), (0.03, 0.042, 0.036), (
        ("yaw", (0, 0, 1), 0.0, 110 * D2R, None),
        ("mcp", (0, 1, 0), -10 * D2R, 90 * D2R, None),
        ("ip", (0, 1, 0), 0.0, 90 * D2R, None),
    ), 0.03, 0.0095, f"{_X}palm")
    fj[0] = _thumb_frame(fj[0])
    links += fl
    joints += fj
    y = {"index": -0.03, "middle": -0.01, "ring": 0.01, "pinky": 0.03}
    length = {"index": (0.05, 0.045), "middle": (0.053, 0.047), "ring": (0.05, 0.045), "pinky": (0.043, 0.04)}
    fl, fj = _finger_links(_X, "index", (0, y["index"], top), (0, 0, 0), (0.0,) + length["index"], (
        ("abd", (1, 0, 0), -10 * D2R, 10 * D2R, None),
        ("mcp", _XFLEX, 0.0, 110 * D2R, None),
        ("pip", _XFLEX, 0.0, 110 * D2R, None),
    ), 0.03, 0.0095, f"{_X}palm")
    links += fl
    joints += fj
    for f in ("middle", "ring", "pinky"):
        fl, fj = _finger_links(_X, f, (0, y[f], top), (0, 0, 0), length[f], (
            ("mcp", _XFLEX, 0.0, 110 * D2R, None),
            ("pip", _XFLEX, 0.0, 110 * D2R, None),
        ), 0.03, 0.0095, f"{_X}palm")
        links += fl
        joints += fj
    return links, joints


def _xhand_spec() -> HandSpec:
    jn = ("thumb_yaw", "thumb_mcp", "thumb_ip", "index_abd", "index_mcp", "index_pip",
          "middle_mcp", "middle_pip", "ring_mcp", "ring_pip", "pinky_mcp", "pinky_pip")
    ranges = {"thumb_yaw": (0, 110), "thumb_mcp": (-10, 90), "thumb_ip": (0, 90), "index_abd": (-10, 10)}
    acts = []
    for j in jn:
        lo, hi = ranges.get(j, (0, 110))
        acts.append(Actuator(f"{_X}{j}_act", f"{_X}{j}", 3.0, lo * D2R, hi * D2R))
    # open: thumb already turned into opposition and lifted back, fingers straight
    open_ctrl = (1.757, 0.15, 0.0, 0.0) + (0.0,) * 8
    # full closure = the posture where thumb and index/middle pads meet (found numerically: pads
    # coincident, normals opposed), ring and little fingers flexed alongside
    close_ctrl = (1.757, 0.85, 0.0, 0.0, 0.957, 0.768, 1.143, 0.432, 1.10, 0.45, 1.05, 0.45)
    return HandSpec(
        name="xhand", palm_body=f"{_X}palm", joint_names=tuple(f"{_X}{j}" for j in jn),
        actuators=tuple(acts), couplings=(),
        tip_bodies=tuple(f"{_X}{f}_{'ip' if f == 'thumb' else 'pip'}_link" for f in FINGERS),
        pad_offset=(_tip_pad(0.0095, 0.003, 0.036, 45 * D2R),) + ((0.0105, 0, 0.032),) * 4,
        pad_size=(0.003, 0.008, 0.009), pad_angle=(45 * D2R, 0.0, 0.0, 0.0, 0.0),
        force_dofs=((1, 2), (4, 5), (6, 7), (8, 9), (10, 11)),
        open_ctrl=open_ctrl, close_ctrl=close_ctrl, mass=1.1, tcp_offset=(0.075, -0.02, 0.129),
        actuator_finger=(0, 0, 0, 1, 1, 1, 2, 2, 3, 3, 4, 4), mount_rpy=MOUNT_RPY,
    )


# -------------------------------------------------------------------------------------------- inspire
_I = "inspire_"


def inspire_description():
    palm_size = (0.028, 0.08, 0.095)
    links, joints = [_palm(_I, palm_size, 0.34)], []
    top = 0.02 + palm_size[2]
    fl, fj = _finger_links(_I, "thumb", THUMB_BASE, (0, 0, 0), (0.03, 0.042, 0.02, 0.018), (
        ("yaw", (0, 0, 1), -0.1, 1.75, None),
        ("pitch", (0, 1, 0), 0.0, 0.90, None),
        ("intermediate", (0, 1, 0), 0.0, 0.36, ("thumb_pitch", 0.4, 0.0)),
        ("distal", (0, 1, 0), 0.0, 0.27, ("thumb_pitch", 0.3, 0.0)),
    ), 0.015, 0.009, f"{_I}palm")
    fj[0] = _thumb_frame(fj[0])
    links += fl
    joints += fj
    y = {"index": -0.027, "middle": -0.009, "ring": 0.009, "pinky": 0.027}
    length = {"index": (0.045, 0.045), "middle": (0.048, 0.047), "ring": (0.045, 0.045), "pinky": (0.038, 0.04)}
    for f in ("index", "middle", "ring", "pinky"):
        fl, fj = _finger_links(_I, f, (0, y[f], top), (0, 0, 0), length[f], (
            ("proximal", _XFLEX, 0.0, 1.47, None),
            ("intermediate", _XFLEX, 0.0, 1.65, (f"{f}_proximal", 1.12, 0.0)),
        ), 0.015, 0.0085, f"{_I}palm")
        links += fl
        joints += fj
    return links, joints


def _inspire_spec() -> HandSpec:
    jn = ("thumb_yaw", "thumb_pitch", "thumb_intermediate", "thumb_distal") + tuple(
        f"{f}_{s}" for f in ("index", "middle", "ring", "pinky") for s in ("proximal", "intermediate"))
    acts = (
        Actuator(f"{_I}thumb_yaw_act", f"{_I}thumb_yaw", 2.0, -0.1, 1.75),
        Actuator(f"{_I}thumb_pitch_act", f"{_I}thumb_pitch", 4.0, 0.0, 0.90),
    ) + tuple(Actuator(f"{_I}{f}_act", f"{_I}{f}_proximal", 3.0, 0.0, 1.47)
              for f in ("index", "middle", "ring", "pinky"))
    couplings = (
        (f"{_I}thumb_intermediate", f"{_I}thumb_pitch", 0.4, 0.0),
        (f"{_I}thumb_distal", f"{_I}thumb_pitch", 0.3, 0.0),
    ) + tuple((f"{_I}{f}_intermediate", f"{_I}{f}_proximal", 1.12, 0.0)
              for f in ("index", "middle", "ring", "pinky"))
    return HandSpec(
        name="inspire", palm_body=f"{_I}palm", joint_names=tuple(f"{_I}{j}" for j in jn),
        actuators=acts, couplings=couplings,
        tip_bodies=(f"{_I}thumb_distal_link",) + tuple(f"{_I}{f}_intermediate_link"
                                                        for f in ("index", "middle", "ring", "pinky")),
        pad_offset=(_tip_pad(0.009, 0.003, 0.018, 65 * D2R),) + ((0.0095, 0, 0.032),) * 4,
        pad_size=(0.003, 0.0075, 0.009), pad_angle=(65 * D2R, 0.0, 0.0, 0.0, 0.0),
        force_dofs=((1, 1), (2, 2), (3, 3), (4, 4), (5, 5)),
        open_ctrl=(1.75, 0.35, 0.0, 0.0, 0.0, 0.0), close_ctrl=(1.75, 0.81, 0.764, 0.776, 0.76, 0.74),
        mass=0.54, tcp_offset=(0.065, -0.02, 0.132), actuator_finger=(0, 0, 1, 2, 3, 4), mount_rpy=MOUNT_RPY,
    )


DESCRIPTIONS = {"xhand": xhand_description, "inspire": inspire_description}
SPECS = {"xhand": _xhand_spec(), "inspire": _inspire_spec()}
