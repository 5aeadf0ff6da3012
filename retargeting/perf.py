"""Timing and accuracy of the teleop retargeting path: ``python -m retargeting.perf``.

``perf_retargeting()`` returns a dict of medians over one 500-frame, 30 Hz keypoint stream:

* ``vector.<hand>``: µs per frame of ``VectorRetargeter.retarget`` (keypoints -> actuator targets,
  2 warm-started solves) on a tracked human hand (``TrackedHand`` defaults), and the mean distance
  between the robot's palm→tip vectors and the scaled human targets (part of it is the human
  pose being outside the robot's reach, which no solver removes);
* ``reachable.inspire``: both solvers, ours and — if ``dex_retargeting`` is importable —
  dex-retargeting 0.5.0's ``VectorOptimizer`` (nlopt SLSQP, Huber loss, its low-pass filter off,
  scaling 1), on the same Inspire URDF and the same stream of target vectors, made from a robot
  joint trajectory so that the exact answer is known: µs per frame and fingertip-vector error;
* ``clik.<hand>``: µs per CLIK control step (``iters`` warm-started iterations) and per iteration
  while the tcp follows the stream's wrist path, and the tcp error after each step.
"""

from __future__ import annotations

import json
import time

import numpy as np

from .clik import CLIK
from .human_hand import D2R, N_PARAMS, OPP, RELAXED, keypoints, synthetic_keypoints
from .kinematics import HandKinematics
from .tracking import TrackedHand
from .vector import VectorRetargeter

RATE_HZ = 30.0

#: a power-grasp-like closed hand (rad) for the synthetic stream
CLOSED = np.zeros(N_PARAMS)
for _i in range(1, 5):
    CLOSED[4 * _i:4 * _i + 3] = np.array([65.0, 85.0, 50.0]) * D2R
CLOSED[0:4] = np.array([30.0, 35.0, 35.0, 30.0]) * D2R
CLOSED[OPP] = 60 * D2R


def human_stream(n: int = 500, rate_hz: float = RATE_HZ, seed: int = 0):
    """True human keypoints (n, 21, 3) of a hand opening and closing (0.4 Hz, fingers out of phase)
    while the wrist moves on a 5 cm circle and rolls ±0.3 rad (0.25 Hz); returns (times, keypoints,
    wrist positions (n, 3), wrist rotations (n, 3, 3)), palm facing down, fingers along +x."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate_hz
    phase = rng.uniform(0, 0.6, 5)
    R0 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])   # palm axes in the world
    kps, ps, Rs = [], [], []
    for tk in t:
        params = RELAXED.copy()
        for i in range(5):
            idx = list(range(4 * i, 4 * i + 4)) + ([OPP] if i == 0 else [])
            ai = 0.5 - 0.5 * np.cos(2 * np.pi * 0.4 * tk - phase[i])
            params[idx] = RELAXED[idx] + ai * (CLOSED[idx] - RELAXED[idx])
        w = 2 * np.pi * 0.25 * tk
        p = np.array([0.45 + 0.05 * np.cos(w), 0.05 * np.sin(w), 0.35])
        roll = 0.3 * np.sin(w)
        c, s = np.cos(roll), np.sin(roll)
        R = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]]) @ R0
        kps.append(keypoints(params, (R, p)))
        ps.append(p)
        Rs.append(R)
    return t, np.array(kps), np.array(ps), np.array(Rs)


def robot_stream(hand: str, n: int = 500, rate_hz: float = RATE_HZ, seed: int = 0) -> np.ndarray:
    """Robot hand joint trajectory (n, 12): the open->close synergy at 0.4 Hz, fingers out of
    phase, the thumb's rotation swept across its range at 0.15 Hz."""
    kin = HandKinematics(hand)
    rng = np.random.default_rng(seed)
    o, c = np.asarray(kin.spec.open_ctrl), np.asarray(kin.spec.close_ctrl)
    fin = np.asarray(kin.spec.actuator_finger)
    phase = rng.uniform(0, 0.6, 5)[fin]
    lo, hi = kin.act_lower, kin.act_upper
    out = []
    for tk in np.arange(n) / rate_hz:
        a = 0.5 - 0.5 * np.cos(2 * np.pi * 0.4 * tk - phase)
        ctrl = o + a * (c - o)
        ctrl[0] = lo[0] + (0.2 + 0.6 * (0.5 - 0.5 * np.cos(2 * np.pi * 0.15 * tk))) * (hi[0] - lo[0])
        out.append(kin.full_q(np.clip(ctrl, lo, hi)))
    return np.array(out)


def _dex_optimizer(hand: str):
    """dex-retargeting's vector retargeting on our URDF, or None if the package is absent."""
    try:
        from dex_retargeting.retargeting_config import RetargetingConfig
    except Exception:      # optional extra: not installed, or torch / six / nlopt missing
        return None
    from benchmark.sim.robots import urdf_path

    from .kinematics import as_spec, tip_frame_names
    spec = as_spec(hand)
    cfg = RetargetingConfig(
        type="vector", urdf_path=str(urdf_path(hand, with_arm=False)),
        target_joint_names=[a.joint for a in spec.actuators],
        target_origin_link_names=[spec.palm_body] * 5, target_task_link_names=list(tip_frame_names(spec)),
        target_link_human_indices=np.array([[0] * 5, [4, 8, 12, 16, 20]]), scaling_factor=1.0,
        low_pass_alpha=-1.0)
    return cfg.build()


def _median_us(x) -> float:
    return float(np.median(x) * 1e6)


def _row(times, errs, skip: int = 10) -> dict:
    """Medians/means after the first ``skip`` frames (both solvers start cold, from the open hand
    and from mid-range respectively); the error is the mean over the five fingers."""
    e = np.asarray(errs[skip:]) * 1e3
    return {"us_per_frame": _median_us(times[skip:]), "tip_vector_error_mm_mean": float(e.mean()),
            "tip_vector_error_mm_p99": float(np.percentile(e, 99)), "tip_vector_error_mm_max": float(e.max())}


def perf_retargeting(n_frames: int = 500, seed: int = 0, clik_iters: int = 3, dex: bool = True) -> dict:
    out: dict = {"n_frames": n_frames, "rate_hz": RATE_HZ}
    t, kp_true, wrist_p, wrist_R = human_stream(n_frames, seed=seed)
    tracked = TrackedHand(seed=seed).track(t, kp_true).keypoints

    for hand in ("xhand", "inspire"):
        rt = VectorRetargeter(hand)
        times, errs = [], []
        for k in range(n_frames):
            t0 = time.perf_counter()
            rt.retarget(tracked[k])
            times.append(time.perf_counter() - t0)
            errs.append(np.linalg.norm(rt.tip_vectors() - rt.target_vectors(tracked[k]), axis=1))
        out[f"vector.{hand}"] = {"us_per_frame": _median_us(times[10:]), "solves_per_frame": rt.solves_per_frame,
                                 "target_error_mm_mean": float(np.mean(errs) * 1e3),
                                 "target_error_mm_per_finger": (np.mean(errs, axis=0) * 1e3).round(2).tolist()}

        clik = CLIK(hand)
        off = np.asarray(rt.spec.tcp_offset)
        q = np.array(clik.q_ref)
        p0, R0 = clik.fk(q)
        steps, pe, re = [], [], []
        for k in range(n_frames):
            # tcp target: the tracked wrist path, shifted so that it starts at the home tcp
            tp = p0 + (wrist_p[k] - wrist_p[0]) + (wrist_R[k] - wrist_R[0]) @ off
            tR = wrist_R[k] @ wrist_R[0].T @ R0
            t0 = time.perf_counter()
            q = clik.solve(q, tp, tR, iters=clik_iters)
            steps.append(time.perf_counter() - t0)
            pe.append(np.linalg.norm(clik.last_error[:3]))
            re.append(np.linalg.norm(clik.last_error[3:]))
        out[f"clik.{hand}"] = {"iters_per_step": clik_iters, "us_per_step": _median_us(steps[10:]),
                               "us_per_iter": _median_us(steps[10:]) / clik_iters,
                               "pos_error_mm_mean": float(np.mean(pe) * 1e3),
                               "rot_error_deg_mean": float(np.degrees(np.mean(re)))}

    # side by side on reachable targets (inspire): exact answer known
    hand = "inspire"
    kin = HandKinematics(hand)
    qs = robot_stream(hand, n_frames, seed=seed)
    vecs = np.array([kin.tip_vectors(q) for q in qs])
    rng = np.random.default_rng(seed)
    row: dict = {}
    rt = VectorRetargeter(hand, scale=1.0)
    kps = [synthetic_keypoints(v, (np.eye(3), rng.normal(0, 0.1, 3))) for v in vecs]
    times, errs = [], []
    for k in range(n_frames):
        t0 = time.perf_counter()
        rt.retarget(kps[k])
        times.append(time.perf_counter() - t0)
        errs.append(np.linalg.norm(kin.tip_vectors(rt.q) - vecs[k], axis=1).mean())
    row["ours"] = _row(times, errs)
    seq = _dex_optimizer(hand) if dex else None
    if seq is None:
        row["dex_retargeting"] = None
    else:
        names = list(seq.joint_names)
        perm = [names.index(j) for j in kin.spec.joint_names]
        times, errs = [], []
        for k in range(n_frames):
            t0 = time.perf_counter()
            qd = seq.retarget(vecs[k])
            times.append(time.perf_counter() - t0)
            errs.append(np.linalg.norm(kin.tip_vectors(np.asarray(qd, float)[perm]) - vecs[k], axis=1).mean())
        row["dex_retargeting"] = _row(times, errs)
        row["speedup"] = row["dex_retargeting"]["us_per_frame"] / row["ours"]["us_per_frame"]
    out["reachable.inspire"] = row
    return out


if __name__ == "__main__":
    print(json.dumps(perf_retargeting(), indent=2))
