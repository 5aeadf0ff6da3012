"""Small rotation helpers (MuJoCo quaternions are w, x, y, z)."""

from __future__ import annotations

import mujoco
import numpy as np


def quat_to_mat(q) -> np.ndarray:
    m = np.empty(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


def mat_to_quat(mat) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.asarray(mat, dtype=float).reshape(9))
    return q


def rotvec_to_mat(rv) -> np.ndarray:
    rv = np.asarray(rv, dtype=float)
    theta = np.linalg.norm(rv)
    if theta < 1e-12:
        return np.eye(3)
    k = rv / theta
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * kx + (1 - np.cos(theta)) * kx @ kx


def mat_to_rotvec(mat) -> np.ndarray:
    q = mat_to_quat(mat)
    v = np.empty(3)
    mujoco.mju_quat2Vel(v, q, 1.0)
    return v


def rot_error(r_target: np.ndarray, r_current: np.ndarray) -> np.ndarray:
    """Rotation vector taking ``r_current`` to ``r_target`` in the world frame."""
    return mat_to_rotvec(r_target @ r_current.T)


def axis_angle_mat(axis, angle) -> np.ndarray:
    axis = np.asarray(axis, dtype=float)
    return rotvec_to_mat(axis / np.linalg.norm(axis) * angle)


def look_at_xyaxes(eye, target, up=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """Camera x and y axes (MuJoCo cameras look along their -z) for a camera at ``eye``."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    fwd = target - eye
    fwd /= np.linalg.norm(fwd)
    x = np.cross(fwd, up)
    x /= np.linalg.norm(x)
    y = np.cross(x, fwd)
    return x, y


def xyaxes_quat(x, y) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    z = np.cross(x, y)
    return mat_to_quat(np.stack([x, y, z], axis=1))


def slerp_mat(r0: np.ndarray, r1: np.ndarray, s: float) -> np.ndarray:
    return rotvec_to_mat(mat_to_rotvec(r1 @ r0.T) * s) @ r0
