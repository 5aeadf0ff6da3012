"""Building blocks shared by the task modules: objects, markers, poses, grasp orientations."""

from __future__ import annotations

import mujoco
import numpy as np

from benchmark.sim.controllers import EE_REF_ROT
from benchmark.sim.geometry import axis_angle_mat, mat_to_quat
from benchmark.sim.scene import OBJ_CONAFF, OBJ_CONTYPE, TABLE_TOP

GEOM = mujoco.mjtGeom


def top_grasp(yaw: float = 0.0, pitch: float = 0.0) -> np.ndarray:
    """Grasp from above: palm down, fingers forward (``EE_REF_ROT``), turned by ``yaw`` about the
    world z axis and pitched by ``pitch`` about the palm's y axis (positive points the fingers
    down). The thumb closes from the robot's side, the fingers from the far side."""
    return axis_angle_mat((0, 0, 1), yaw) @ EE_REF_ROT @ axis_angle_mat((0, 1, 0), pitch)


def add_object(spec: mujoco.MjSpec, name: str, pos=(0.5, 0.0, 0.05), free: bool = True, parent=None):
    body = (parent or spec.worldbody).add_body(name=name, pos=list(pos))
    if free:
        body.add_freejoint(name=f"{name}_free")
    return body


def add_geom(body, name: str, kind, size, rgba=(0.8, 0.3, 0.2, 1.0), mass: float | None = None,
             pos=(0, 0, 0), quat=None, friction=(0.9, 0.005, 0.0001), condim: int = 4, collide: bool = True,
             **kw):
    g = body.add_geom(name=name, type=kind, size=list(size) + [0] * (3 - len(size)), pos=list(pos),
                      rgba=list(rgba), **kw)
    if quat is not None:
        g.quat = list(quat)
    if mass is not None:
        g.mass = mass
    g.friction = list(friction)
    g.condim = condim
    g.contype, g.conaffinity = (OBJ_CONTYPE, OBJ_CONAFF) if collide else (0, 0)
    return g


def add_marker(spec: mujoco.MjSpec, name: str, pos, radius: float, rgba=(0.2, 0.8, 0.3, 0.35)):
    """A visual-only disc on the table (target zones)."""
    g = spec.worldbody.add_geom(name=name, type=GEOM.mjGEOM_CYLINDER, size=[radius, 0.0005, 0],
                                pos=[pos[0], pos[1], TABLE_TOP + 0.0006], rgba=list(rgba))
    g.contype = g.conaffinity = 0
    return g


def free_qpos_adr(model: mujoco.MjModel, body: str) -> int:
    return int(model.jnt_qposadr[model.body(body).jntadr[0]])


def set_free_pose(model: mujoco.MjModel, data: mujoco.MjData, body: str, pos, yaw: float = 0.0, quat=None) -> None:
    a = free_qpos_adr(model, body)
    data.qpos[a:a + 3] = pos
    data.qpos[a + 3:a + 7] = quat if quat is not None else mat_to_quat(axis_angle_mat((0, 0, 1), yaw))
    data.qvel[model.jnt_dofadr[model.body(body).jntadr[0]]:][:6] = 0.0


def uniform(rng: np.random.Generator, lo, hi):
    return rng.uniform(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))


def yaw_of(mat: np.ndarray) -> float:
    return float(np.arctan2(mat[1, 0], mat[0, 0]))


def tilt_deg(mat: np.ndarray) -> float:
    """Angle between the body's z axis and world z, degrees."""
    return float(np.degrees(np.arccos(np.clip(mat[2, 2], -1.0, 1.0))))
