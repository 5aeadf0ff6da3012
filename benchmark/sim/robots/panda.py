"""Franka Emika Panda, 7-DoF, from public parameters.

Kinematics: the joint origins of ``franka_description`` (Craig DH: d1=0.333, d3=0.316,
a4=0.0825, a5=-0.0825, d5=0.384, a7=0.088, flange d=0.107). Limits and torques: Franka
datasheet. Masses and centres of mass: Gaz et al., "Dynamic identification of the Franka Emika
Panda robot", RA-L 2019 (rounded); inertias from cylinders of the same mass. Geometry is
primitive (cylinders). The arm is gravity compensated in simulation (body ``gravcomp``).
"""

from __future__ import annotations

import numpy as np

from .urdf import Geom, Joint, Link, cylinder_inertia

HALF_PI = np.pi / 2

JOINT_NAMES = tuple(f"panda_joint{i}" for i in range(1, 8))
LOWER = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
UPPER = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
EFFORT = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
VELOCITY = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
#: "ready" pose of the Franka examples; the flange sits at about (0.307, 0, 0.590) m with the
#: flange z axis pointing down.
HOME = (0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4)

# (xyz, rpy) of joint i's origin in link i-1
_ORIGINS = (
    ((0, 0, 0.333), (0, 0, 0)),
    ((0, 0, 0), (-HALF_PI, 0, 0)),
    ((0, -0.316, 0), (HALF_PI, 0, 0)),
    ((0.0825, 0, 0), (HALF_PI, 0, 0)),
    ((-0.0825, 0.384, 0), (-HALF_PI, 0, 0)),
    ((0, 0, 0), (HALF_PI, 0, 0)),
    ((0.088, 0, 0), (HALF_PI, 0, 0)),
)
# (mass kg, com xyz in link frame) after Gaz et al. 2019
_MASS = (
    (4.971, (0.0039, 0.0021, -0.0476)),
    (0.647, (-0.0031, -0.0287, 0.0035)),
    (3.229, (0.0275, 0.0393, -0.0663)),
    (3.588, (-0.0532, 0.1044, 0.0275)),
    (1.226, (-0.0120, 0.0410, -0.0384)),
    (1.667, (0.0601, -0.0141, -0.0105)),
    (0.736, (0.0105, -0.0043, 0.0617)),
)
# collision cylinders (radius, length, xyz, rpy) per link, coarse
_GEOMS = {
    0: [Geom("cylinder", (0.07, 0.14), (0, 0, 0.07))],
    1: [Geom("cylinder", (0.06, 0.18), (0, 0, -0.12))],
    2: [Geom("cylinder", (0.06, 0.12), (0, -0.04, 0), (HALF_PI, 0, 0))],
    3: [Geom("cylinder", (0.055, 0.16), (0, 0, -0.08))],
    4: [Geom("cylinder", (0.055, 0.12), (0, 0.05, 0), (HALF_PI, 0, 0))],
    5: [Geom("cylinder", (0.055, 0.22), (0, 0.08, -0.12)), Geom("cylinder", (0.045, 0.1), (0, 0, 0))],
    6: [Geom("cylinder", (0.05, 0.08), (0.04, 0, 0), (0, HALF_PI, 0))],
    7: [Geom("cylinder", (0.045, 0.06), (0, 0, 0.06))],
}
FLANGE_OFFSET = 0.107


def panda_links_joints(prefix: str = "panda_") -> tuple[list[Link], list[Joint]]:
    links = [Link(f"{prefix}link0", 2.9, (-0.04, 0, 0.05), (0.01, 0.01, 0.01), _GEOMS[0])]
    joints: list[Joint] = []
    for i in range(1, 8):
        mass, com = _MASS[i - 1]
        inertia = cylinder_inertia(mass, 0.06, 0.2)
        links.append(Link(f"{prefix}link{i}", mass, com, inertia, _GEOMS[i]))
        xyz, rpy = _ORIGINS[i - 1]
        joints.append(Joint(JOINT_NAMES[i - 1], f"{prefix}link{i - 1}", f"{prefix}link{i}", "revolute",
                            xyz, rpy, (0, 0, 1), LOWER[i - 1], UPPER[i - 1], EFFORT[i - 1], VELOCITY[i - 1]))
    links.append(Link(f"{prefix}flange"))
    joints.append(Joint(f"{prefix}flange_joint", f"{prefix}link7", f"{prefix}flange", "fixed",
                        (0, 0, FLANGE_OFFSET)))
    return links, joints
