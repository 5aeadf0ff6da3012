"""A 21-keypoint human hand: kinematic model, simulated VR hand tracker, and robot -> human posing.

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
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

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


# ------------------------------------------------------------------------------------- VR tracker
_MEAN_NORM_3D = 2.0 * np.sqrt(2.0 / np.pi)   # E|n| for n ~ N(0, I_3)


@functools.lru_cache(maxsize=32)
def _calibrate_local_sigma(angle_err_rad: float, model: HumanHandModel, n: int = 3000) -> float:
    """Per-axis std (m) of independent per-keypoint noise giving a mean joint-angle error of
    ``angle_err_rad`` on the RELAXED pose (bisection on common random numbers, fixed seed)."""
    kp = keypoints(RELAXED, model=model)
    a0 = joint_angles(kp)
    xi = np.random.default_rng(12345).standard_normal((n, N_KP, 3))

    def err(s):
        return float(np.mean(np.abs(joint_angles(kp + s * xi) - a0)))

    lo, hi = 0.0, 0.03
    if err(hi) < angle_err_rad:
        return hi
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if err(mid) < angle_err_rad else (lo, mid)
    return 0.5 * (lo + hi)


class TrackingResult(NamedTuple):
    keypoints: np.ndarray      # (T, 21, 3) reported keypoints, m (first released frame held before it)
    capture_time: np.ndarray   # (T,) capture time of the reported frame, s (nan before the first release)
    valid: np.ndarray          # (T,) a frame had been released
    dropped: np.ndarray        # (T, 5) finger held from an earlier frame in the reported frame


@dataclass
class TrackedHand:
    """A VR hand tracker (Quest-style) fed with the true hand: noise, delay, frame rate, dropouts.

    The error of a frame = a whole-hand offset (shared by the 21 keypoints: moves the fingertips,
    leaves the joint angles) + independent per-keypoint noise (moves both). The per-keypoint
    part's size is set so that the mean joint-angle error (``joint_angles``) on the RELAXED pose is
    ``joint_angle_error_deg``; the whole-hand part then tops the mean 3-D fingertip error up to
    ``tip_error_m``. Both follow an Ornstein-Uhlenbeck process over frames (tracking errors are
    slow biases more than jitter), with stationary statistics equal to the published means.

    Timing: frames are captured at ``rate_hz`` (at the first ``update`` call at or after each
    capture instant, i.e. quantised to the caller's tick), released ``delay_s`` later and held until
    the next release (sample-and-hold). Dropouts: a finger that is self-occluded at capture (the
    headset sees the back of the hand and the fingertip is curled ``occlusion_depth_m`` or more
    to the palmar side of the palm plane) is lost with probability ``dropout_p`` per frame; a lost
    finger keeps its last reported keypoints in the palm frame (it moves rigidly with the hand).
    """

    #: mean 3-D fingertip position error, m — Abdlkarim et al., Behav Res Methods 56:1052 (2023)
    tip_error_m: float = 0.011
    #: mean finger joint-angle error, deg — same source
    joint_angle_error_deg: float = 9.6
    #: capture-to-report delay, s — same source (38–45 ms between preprint and journal)
    delay_s: float = 0.045
    #: tracking rate, Hz — Meta developer docs (30 Hz default, 60 Hz high-frequency mode)
    rate_hz: float = 30.0
    #: per-frame probability of losing a self-occluded finger [EST, 0.05–0.2]; held at its last pose
    dropout_p: float = 0.1
    #: correlation time of the tracking error, s; 0 = white per frame [EST, 0–0.3]
    noise_corr_s: float = 0.1
    #: unit vector from the hand to the headset, tracker frame: above the hand by default [EST]
    view_dir: tuple[float, float, float] = (0.0, 0.0, 1.0)
    #: palmar depth of a fingertip (m) beyond which a finger seen from the back is occluded [EST, 0.01–0.03]
    occlusion_depth_m: float = 0.02
    seed: int = 0
    model: HumanHandModel = field(default_factory=lambda: DEFAULT_HAND)

    def __post_init__(self):
        self.sigma_local = (_calibrate_local_sigma(float(self.joint_angle_error_deg * D2R), self.model)
                            if self.joint_angle_error_deg > 0 else 0.0)
        total = self.tip_error_m / _MEAN_NORM_3D
        if total < self.sigma_local:
            raise ValueError(f"tip_error_m={self.tip_error_m} is too small for joint_angle_error_deg="
                             f"{self.joint_angle_error_deg} (per-keypoint noise alone gives "
                             f"{self.sigma_local * _MEAN_NORM_3D:.4f} m)")
        self.sigma_common = float(np.sqrt(total ** 2 - self.sigma_local ** 2))
        v = np.asarray(self.view_dir, dtype=float)
        self._view = v / np.linalg.norm(v)
        self.reset()

    @property
    def frame_dt(self) -> float:
        return 1.0 / self.rate_hz

    def reset(self, t0: float = 0.0) -> None:
        """Forget all frames; the first capture happens at ``t0``."""
        self.rng = np.random.default_rng(self.seed)
        self._next_capture = float(t0)
        self._k = 0
        self._t0 = float(t0)
        self._queue: list[tuple[float, float, np.ndarray, np.ndarray]] = []
        self._shown: tuple[float, np.ndarray, np.ndarray] | None = None
        self._n_common = self.rng.standard_normal(3) * self.sigma_common
        self._n_local = self.rng.standard_normal((N_KP, 3)) * self.sigma_local
        self._held_local: np.ndarray | None = None    # (21, 3) last reported keypoints, palm frame

    def occluded(self, kp: np.ndarray) -> np.ndarray:
        """(5,) bool: fingers self-occluded as seen from the headset (``view_dir``)."""
        R, o = palm_frame(kp)
        normal = R[:, 0]
        if normal @ self._view >= 0.0:     # the palm faces the headset: curled fingers are visible
            return np.zeros(5, dtype=bool)
        depth = (np.asarray(kp)[list(TIP_KP)] - o) @ normal
        return depth > self.occlusion_depth_m

    def _capture(self, kp_true: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._k > 0:
            a = np.exp(-self.frame_dt / self.noise_corr_s) if self.noise_corr_s > 0 else 0.0
            b = np.sqrt(1.0 - a * a)
            self._n_common = a * self._n_common + b * self.sigma_common * self.rng.standard_normal(3)
            self._n_local = a * self._n_local + b * self.sigma_local * self.rng.standard_normal((N_KP, 3))
        kp = kp_true + self._n_common + self._n_local
        occ = self.occluded(kp_true)
        drop = occ & (self.rng.random(5) < self.dropout_p)
        if self._held_local is None:
            drop[:] = False
        R, o = palm_frame(kp)
        if drop.any():
            for i in np.flatnonzero(drop):
                idx = list(FINGER_KP[i])
                kp[idx] = self._held_local[idx] @ R.T + o
        self._held_local = (kp - o) @ R
        self._k += 1
        return kp, drop

    def update(self, t: float, kp_true) -> np.ndarray | None:
        """Feed the true keypoints (21, 3) at time ``t`` (s, non-decreasing); returns the keypoints
        the tracker reports at ``t`` (21, 3), or None before its first frame is released."""
        kp_true = np.asarray(kp_true, dtype=float)
        while self._next_capture <= t + 1e-12:
            kp, drop = self._capture(kp_true)
            self._queue.append((self._next_capture + self.delay_s, self._next_capture, kp, drop))
            self._next_capture = self._t0 + self._k * self.frame_dt
        while self._queue and self._queue[0][0] <= t + 1e-12:
            _, tc, kp, drop = self._queue.pop(0)
            self._shown = (tc, kp, drop)
        return None if self._shown is None else self._shown[1].copy()

    @property
    def shown_capture_time(self) -> float:
        """Capture time (s) of the frame reported now; nan before the first release."""
        return float("nan") if self._shown is None else self._shown[0]

    @property
    def shown_dropped(self) -> np.ndarray:
        return np.zeros(5, dtype=bool) if self._shown is None else self._shown[2].copy()

    def track(self, times: Sequence[float], kp_true: np.ndarray) -> TrackingResult:
        """Offline: run the tracker over a true trajectory (T, 21, 3) sampled at ``times`` (T,)."""
        times = np.asarray(times, dtype=float)
        kp_true = np.asarray(kp_true, dtype=float)
        self.reset(times[0])
        T = len(times)
        out = np.zeros_like(kp_true)
        tc = np.full(T, np.nan)
        valid = np.zeros(T, dtype=bool)
        dropped = np.zeros((T, 5), dtype=bool)
        for k in range(T):
            r = self.update(times[k], kp_true[k])
            if r is not None:
                out[k], tc[k], valid[k], dropped[k] = r, self.shown_capture_time, True, self.shown_dropped
        if valid.any():
            out[~valid] = out[np.argmax(valid)]
        return TrackingResult(out, tc, valid, dropped)


# --------------------------------------------------------------------------- robot -> human posing
def human_params_from_robot(hand, q_hand, model: HumanHandModel = DEFAULT_HAND, scale=None,
                            params0=None, iters: int = 30, prior_weight: float = 1e-6) -> np.ndarray:
    """Human parameters (21,) whose fingertips match a robot hand configuration.

    ``hand``: a HandSpec or hand name; ``q_hand``: the 12 hand joints (``hand.joint_names``) or the
    actuator targets (``hand.n_act``; couplings applied). Targets: the robot's palm→tip vectors
    (robot palm frame) divided by the per-finger scale factors of the retargeting (default
    ``vector.finger_scales(hand, model)``), i.e. the human pose that vector retargeting maps back
    to ``q_hand``. Each finger is fitted on its own (4 angles; the thumb 5 with opposition) by
    Levenberg-Marquardt with batched central-difference Jacobians and box limits, from
    ``params0`` (e.g. the previous frame's result; default RELAXED), with a weak prior
    (``prior_weight``, m²/rad²) towards RELAXED and towards the human DIP ≈ 2/3 PIP coupling that
    picks one of the redundant solutions. A target the human finger cannot reach (the robot's
    fingers are parallel and evenly spaced, the human's splay: e.g. the straight robot little
    finger is ≈ 8 mm, after scaling, inside the human one's adduction range) gives the nearest
    reachable pose; ``fit_error`` reports the residual per finger.
    """
    from .kinematics import HandKinematics
    from .vector import finger_scales

    kin = _hand_kin(hand) if isinstance(hand, str) else HandKinematics(hand)
    vr = kin.tip_vectors(kin.full_q(q_hand))
    s = finger_scales(kin.spec, model) if scale is None else np.broadcast_to(np.asarray(scale, float), (5,))
    target = vr / np.asarray(s)[:, None]
    params = (RELAXED if params0 is None else np.asarray(params0, dtype=float)).copy()
    w = np.sqrt(prior_weight)
    h = 1e-6
    for i in range(5):
        idx = finger_params(i)
        k = len(idx)
        p = np.clip(params[idx], PARAM_LOWER[idx], PARAM_UPPER[idx])
        lo, hi = PARAM_LOWER[idx], PARAM_UPPER[idx]
        prior = RELAXED[idx]

        def resid(P, i=i, prior=prior):    # (B, k) -> (B, m)
            r = [finger_fk(i, P, model)[..., 3, :] - target[i], w * (P - prior)]
            if i > 0:
                r.append(w * 10.0 * (P[..., 2:3] - 2.0 / 3.0 * P[..., 1:2]))
            return np.concatenate(r, axis=-1)

        steps = np.concatenate([h * np.eye(k), -h * np.eye(k)])
        lam = 1e-6
        r = resid(p[None])[0]
        for _ in range(iters):
            R = resid(p + steps)
            J = ((R[:k] - R[k:]) / (2 * h)).T
            dp = np.linalg.solve(J.T @ J + lam * np.eye(k), -J.T @ r)
            p_new = np.clip(p + dp, lo, hi)
            r_new = resid(p_new[None])[0]
            if r_new @ r_new < r @ r:
                done = r @ r - r_new @ r_new < 1e-14
                p, r, lam = p_new, r_new, max(lam * 0.3, 1e-9)
                if done:
                    break
            else:
                lam *= 10.0
                if lam > 1e3:
                    break
        params[idx] = p
    return params


@functools.lru_cache(maxsize=4)
def _hand_kin(name: str):
    from .kinematics import HandKinematics
    return HandKinematics(name)


def fit_error(hand, q_hand, params, model: HumanHandModel = DEFAULT_HAND, scale=None) -> np.ndarray:
    """(5,) distance (m, robot palm frame) between the robot's palm→tip vectors at ``q_hand`` and the
    scaled human ones of ``params``: what ``human_params_from_robot`` could not match."""
    from .vector import finger_scales

    kin = _hand_kin(hand) if isinstance(hand, str) else _hand_kin(hand.name)
    s = finger_scales(kin.spec, model) if scale is None else np.broadcast_to(np.asarray(scale, float), (5,))
    vh = tip_vectors(keypoints(params, model=model)) * np.asarray(s)[:, None]
    return np.linalg.norm(vh - kin.tip_vectors(kin.full_q(q_hand)), axis=1)


__all__ = ["DEFAULT_HAND", "FINGER_KP", "HumanHandModel", "N_KP", "N_PARAMS", "PARAM_LOWER", "PARAM_NAMES",
           "PARAM_UPPER", "RELAXED", "TIP_KP", "TrackedHand", "TrackingResult", "clip_params", "finger_fk",
           "finger_params", "fit_error", "human_params_from_robot", "joint_angles", "keypoints", "palm_frame",
           "synthetic_keypoints", "tip_vectors"]
