"""A 21-keypoint human hand: the kinematic model (the tracker is :mod:`retargeting.tracking`, robot ->
human posing :mod:`retargeting.fitting`).

Keypoints follow the MediaPipe / MANO-21 order: 0 wrist, then four per finger from the base to the
tip, thumb (1 CMC, 2 MCP, 3 IP, 4 tip), index (5 MCP, 6 PIP, 7 DIP, 8 tip), middle (9..12),
ring (13..16), little finger (17..20).

Palm frame (the same convention as the robot hands' ``<hand>_palm`` frame): origin at the wrist
keypoint, +z from the wrist towards the middle-finger MCP (along the fingers), +y towards the little
finger, +x = y × z out of the palm (the side the fingers curl to). The thumb sits at −y, as on the
robot hands, so a human pose and a robot pose of "the same" grasp need no mirroring.

Parameters (``N_PARAMS`` = 21 angles, rad, order ``PARAM_NAMES``): per finger three flexions and
one abduction — fingers (MCP, PIP, DIP, abduction), thumb (CMC flexion, MCP, IP, palmar abduction) —
then the thumb's opposition. Flexion turns about the segment's local +y (positive curls towards
+x); finger abduction turns about the palm's +x (positive towards the thumb, like the robot's
``index_abd``); thumb opposition turns the whole thumb about the palm's +z at the CMC, swinging it
out of the palm plane in front of the fingers.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from benchmark.sim.robots import FINGERS

D2R = np.pi / 180
N_KP = 21
WRIST = 0
FINGER_KP = ((1, 2, 3, 4), (5, 6, 7, 8), (9, 10, 11, 12), (13, 14, 15, 16), (17, 18, 19, 20))
TIP_KP = (4, 8, 12, 16, 20)
_TIP_IDX = np.array(TIP_KP)
BASE_KP = (1, 5, 9, 13, 17)
INDEX_MCP, MIDDLE_MCP, PINKY_MCP = 5, 9, 17

_JOINTS = {"thumb": ("cmc", "mcp", "ip", "abd")}
PARAM_NAMES: tuple[str, ...] = tuple(
    f"{f}_{j}" for f in FINGERS for j in _JOINTS.get(f, ("mcp", "pip", "dip", "abd"))) + ("thumb_opp",)
N_PARAMS = len(PARAM_NAMES)
OPP = N_PARAMS - 1

#: Range of motion (deg), clipped by ``clip_params``. Fingers: AAOS normal values (Greene &
#: Heckman 1994) [R]: MCP 0–90 (20 of hyperextension kept), PIP 0–100, DIP 0–90; abduction ±20
#: (index), ±15 (others) [EST]. Thumb: MCP 0–50 and IP 0–80 (AAOS) [R], 10 of IP hyperextension,
#: CMC flexion −10–50, palmar abduction 0–50, opposition 0–90 [EST] (the model's CMC is a
#: simplification of the saddle joint: three angles for two DoF plus the coupled axial rotation).
_LIMITS_DEG = {
    "thumb_cmc": (-10, 50), "thumb_mcp": (0, 50), "thumb_ip": (-10, 80), "thumb_abd": (0, 50),
    "thumb_opp": (0, 90), "index_abd": (-20, 20),
}
_FINGER_LIMITS_DEG = {"mcp": (-20, 90), "pip": (0, 100), "dip": (0, 90), "abd": (-15, 15)}
_LIM = np.array([_LIMITS_DEG[n] if n in _LIMITS_DEG else _FINGER_LIMITS_DEG[n.split("_")[1]]
                 for n in PARAM_NAMES], dtype=float) * D2R
PARAM_LOWER, PARAM_UPPER = _LIM[:, 0].copy(), _LIM[:, 1].copy()


def finger_params(i: int) -> np.ndarray:
    """Indices into the parameter vector of finger ``i`` (FINGERS order); the thumb's includes OPP."""
    idx = [4 * i, 4 * i + 1, 4 * i + 2, 4 * i + 3]
    return np.array(idx + [OPP] if i == 0 else idx)


def clip_params(params) -> np.ndarray:
    return np.clip(params, PARAM_LOWER, PARAM_UPPER)


@dataclass(frozen=True)
class HumanHandModel:
    """Segment lengths and joint positions of an average adult hand (m), palm frame, wrist at 0.

    Phalanges (bone lengths): Buryanov & Kotiuk, "Proportions of hand segments", Int. J. Morphol.
    28(3):755 (2010) [R], means of both sexes rounded to 0.5 mm; the distal segment reaches the
    fingertip keypoint, so 3 mm of pulp is added beyond the distal phalanx [EST]. Thumb metacarpal
    46 mm, same source [R]. MCP and CMC positions: metacarpal lengths of the same source plus about
    20 mm of carpus to the wrist keypoint, laid out for a 58 mm span between the index and little
    MCP centres (hand breadth ≈ 85 mm with soft tissue, ANSUR II adult means ≈ 80–90 mm) [EST].
    The resulting wrist→middle-tip length is 0.180 m, close to the adult hand length of 0.18–0.19 m
    (ANSUR II) once the wrist crease sits ≈ 1 cm distal of the wrist keypoint.
    """

    #: finger base (thumb CMC, finger MCPs) in the palm frame, m
    base: tuple[tuple[float, float, float], ...] = (
        (0.012, -0.022, 0.030), (0.0, -0.023, 0.085), (0.0, 0.0, 0.088), (0.0, 0.018, 0.081),
        (0.0, 0.035, 0.073))
    #: segments base→k1→k2→tip, m (thumb: metacarpal, proximal, distal + pulp)
    segments: tuple[tuple[float, float, float], ...] = (
        (0.046, 0.0315, 0.0245), (0.040, 0.0225, 0.019), (0.0445, 0.0265, 0.0205),
        (0.0415, 0.0255, 0.020), (0.0325, 0.018, 0.018))
    #: rest abduction of each finger (rad, + towards the thumb): the natural splay [EST]
    splay: tuple[float, ...] = (0.0, 4 * D2R, 0.0, -4 * D2R, -9 * D2R)
    #: thumb metacarpal at rest: angle from the palm +z towards −y, and elevation towards +x (rad) [EST]
    thumb_spread: float = 45 * D2R
    thumb_elevation: float = 25 * D2R

    @functools.cached_property
    def thumb_rest(self) -> np.ndarray:
        """Rotation of the thumb's rest frame in the palm: +z along the metacarpal, +y (the flexion
        axis) as close to the palm's −x as possible, so flexion sweeps the thumb across the palm."""
        th, el = self.thumb_spread, self.thumb_elevation
        z = np.array([np.sin(el), -np.sin(th) * np.cos(el), np.cos(th) * np.cos(el)])
        y = np.array([-1.0, 0.0, 0.0])
        y = y - (y @ z) * z
        y /= np.linalg.norm(y)
        return np.column_stack([np.cross(y, z), y, z])

    def finger_lengths(self) -> np.ndarray:
        """Wrist→tip distance of each finger with all angles zero (the flat hand), m."""
        tips = keypoints(np.zeros(N_PARAMS), model=self)[list(TIP_KP)]
        return np.linalg.norm(tips, axis=1)


DEFAULT_HAND = HumanHandModel()


# ---------------------------------------------------------------------------------------- kinematics
def _rx(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def finger_fk(i: int, p: np.ndarray, model: HumanHandModel = DEFAULT_HAND) -> np.ndarray:
    """Keypoints (..., 4, 3) of finger ``i`` in the palm frame from its parameters ``p`` (..., k)
    in ``finger_params(i)`` order."""
    p = np.asarray(p, dtype=float)
    base = np.broadcast_to(np.asarray(model.base[i]), p.shape[:-1] + (3,))
    L = model.segments[i]
    if i == 0:
        R = _rz(p[..., 4]) @ model.thumb_rest @ _rx(p[..., 3]) @ _ry(p[..., 0])
    else:
        R = _rx(p[..., 3] + model.splay[i]) @ _ry(p[..., 0])
    out = [base]
    pos = base
    for k in range(3):
        if k:
            R = R @ _ry(p[..., k])
        pos = pos + R[..., :, 2] * L[k]
        out.append(pos)
    return np.stack(out, -2)


def _as_pose(wrist_pose):
    if wrist_pose is None:
        return np.eye(3), np.zeros(3)
    if isinstance(wrist_pose, tuple | list) and len(wrist_pose) == 2:
        return np.asarray(wrist_pose[0], dtype=float), np.asarray(wrist_pose[1], dtype=float)
    T = np.asarray(wrist_pose, dtype=float)
    return T[:3, :3], T[:3, 3]


def keypoints(params, wrist_pose=None, model: HumanHandModel = DEFAULT_HAND) -> np.ndarray:
    """Forward kinematics: ``params`` (21,) or (N, 21) rad -> keypoints (21, 3) or (N, 21, 3), m.

    ``wrist_pose``: the palm frame in the output frame, a 4×4 matrix or (R 3×3, p 3); None =
    identity (keypoints in the palm frame). ``palm_frame(keypoints(q, (R, p)))`` returns (R, p).
    """
    params = np.asarray(params, dtype=float)
    kp = np.zeros(params.shape[:-1] + (N_KP, 3))
    for i in range(5):
        kp[..., list(FINGER_KP[i]), :] = finger_fk(i, params[..., finger_params(i)], model)
    R, p = _as_pose(wrist_pose)
    return kp @ R.T + p


def palm_frame(kp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, origin) of the palm frame from keypoints (21, 3): origin the wrist, z towards the middle
    MCP, y from the index MCP towards the little-finger MCP made orthogonal to z, x = y × z.
    (Scalar arithmetic: this runs every tracker frame and numpy's overhead dominates at 3-D.)"""
    kp = np.asarray(kp, dtype=float)
    (ox, oy, oz), (ix, iy, iz), (mx, my, mz), (px, py, pz) = kp[[WRIST, INDEX_MCP, MIDDLE_MCP, PINKY_MCP]].tolist()
    zx, zy, zz = mx - ox, my - oy, mz - oz
    n = (zx * zx + zy * zy + zz * zz) ** 0.5
    zx, zy, zz = zx / n, zy / n, zz / n
    yx, yy, yz = px - ix, py - iy, pz - iz
    d = yx * zx + yy * zy + yz * zz
    yx, yy, yz = yx - d * zx, yy - d * zy, yz - d * zz
    n = (yx * yx + yy * yy + yz * yz) ** 0.5
    yx, yy, yz = yx / n, yy / n, yz / n
    R = np.array([[yy * zz - yz * zy, yx, zx], [yz * zx - yx * zz, yy, zy], [yx * zy - yy * zx, yz, zz]])
    return R, kp[WRIST].copy()


def tip_vectors(kp: np.ndarray) -> np.ndarray:
    """Wrist→fingertip vectors (5, 3), m, expressed in the hand's own palm frame."""
    kp = np.asarray(kp, dtype=float)
    R, o = palm_frame(kp)
    return (kp[_TIP_IDX] - o) @ R


def joint_angles(kp: np.ndarray) -> np.ndarray:
    """Unsigned angle (rad) between consecutive bones at the three inner keypoints of each finger
    (thumb CMC, MCP, IP; fingers MCP, PIP, DIP), (..., 15), the bone into the base keypoint being
    wrist→base. This is what a tracker's joint-angle error is measured on."""
    kp = np.asarray(kp, dtype=float)
    out = []
    for chain in FINGER_KP:
        pts = kp[..., [WRIST, *chain], :]
        seg = np.diff(pts, axis=-2)
        seg = seg / np.linalg.norm(seg, axis=-1, keepdims=True)
        cos = np.sum(seg[..., :-1, :] * seg[..., 1:, :], axis=-1)
        out.append(np.arccos(np.clip(cos, -1.0, 1.0)))
    return np.concatenate(out, axis=-1)


def synthetic_keypoints(tip_vecs, wrist_pose=None, model: HumanHandModel = DEFAULT_HAND) -> np.ndarray:
    """Keypoints (21, 3) whose palm frame is ``wrist_pose`` (identity if None) and whose
    wrist→tip vectors, in that palm frame, are ``tip_vecs`` (5, 3): wrist and finger bases from the
    flat model hand, inner keypoints on the straight line base→tip (only the wrist, the MCPs and
    the tips matter to the retargeting). Used to feed robot-space targets through the pipeline."""
    tip_vecs = np.asarray(tip_vecs, dtype=float)
    kp = keypoints(np.zeros(N_PARAMS), model=model)
    for i, chain in enumerate(FINGER_KP):
        b = kp[chain[0]]
        for k, idx in enumerate(chain[1:], start=1):
            kp[idx] = b + (tip_vecs[i] - b) * k / 3
    R, p = _as_pose(wrist_pose)
    return kp @ R.T + p


#: A relaxed hand (rad): fingers slightly curled, thumb resting beside the index. Start of fits
#: and the pose the tracker's angle noise is calibrated on.
RELAXED = np.zeros(N_PARAMS)
for _i in range(1, 5):
    RELAXED[4 * _i:4 * _i + 3] = np.array([20.0, 30.0, 15.0]) * D2R
RELAXED[0:4] = np.array([10.0, 10.0, 10.0, 15.0]) * D2R
RELAXED[OPP] = 20 * D2R
