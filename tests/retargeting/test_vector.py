"""Vector retargeting (placo): round trip through keypoints, couplings, limits, streaming, and the
robot -> human posing helper."""

from __future__ import annotations

import numpy as np
import pytest

from retargeting import (
    HandKinematics,
    LowPass,
    OneEuro,
    VectorRetargeter,
    finger_scales,
    fit_error,
    human_params_from_robot,
    keypoints,
    synthetic_keypoints,
)
from retargeting.perf import robot_stream

HANDS = ["xhand", "inspire"]


def _rot(rng):
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))


@pytest.mark.parametrize("hand", HANDS)
def test_round_trip_random_configurations(hand):
    """q -> robot tips -> keypoints (palm->tip = robot's, scale 1, random wrist pose) -> retarget
    (cold start from the open hand, 40 solves) -> q.

    Measured over 100 configurations: inspire and the xhand fingers come back to tip < 1e-6 m and
    joints < 0.01 rad (exact, 1e-13 m / 1e-9 rad, except nearly straight fingers, which are singular
    for the task: worst 3e-7 m and 2.8e-3 rad). The xhand thumb does in 96 of 100; the other 4 are a curled
    thumb whose tip barely moves with the yaw (tip 0.01 mm, yaw 0.35 rad off), a nearly straight
    thumb (singular: 0.15 mm) and one local minimum at the yaw limit (9.7 mm)."""
    kin = HandKinematics(hand)
    rt = VectorRetargeter(hand, scale=1.0)
    rng = np.random.default_rng(11)
    fingers = np.asarray([a.joint for a in kin.spec.actuators])
    jn = list(kin.spec.joint_names)
    thumb_j = [jn.index(j) for j in fingers[np.asarray(kin.spec.actuator_finger) == 0]]
    other_j = [i for i in range(len(jn)) if i not in thumb_j and not jn[i].startswith(f"{hand}_thumb")]
    thumb_ok = []
    n = 30
    for _ in range(n):
        q = kin.random_q(rng)
        v = kin.tip_vectors(q)
        kp = synthetic_keypoints(v, (_rot(rng), rng.normal(0, 0.5, 3)))
        rt.reset()
        for _ in range(40):
            ctrl = rt.retarget(kp)
        tip_err = np.linalg.norm(kin.tip_vectors(rt.q) - v, axis=1)
        dq = np.abs(rt.q - q)
        assert tip_err[1:].max() < 1e-6 and dq[other_j].max() < 1e-2, (q, tip_err, dq)
        thumb_ok.append(tip_err[0] < 1e-6 and dq[thumb_j].max() < 1e-3)
        if thumb_ok[-1]:
            assert np.abs(ctrl - kin.actuators(q)).max() < 1e-2     # output = actuator targets of rt.q
    assert np.mean(thumb_ok) >= (1.0 if hand == "inspire" else 0.85), np.mean(thumb_ok)


@pytest.mark.parametrize("hand", HANDS)
def test_streaming_two_solves_track_reachable_motion(hand):
    """Warm-started, 2 solves per 30 Hz frame on a grasp-synergy trajectory: after 10 frames the
    tip error stays < 0.05 mm (measured ≈ 1e-5 mm)."""
    kin = HandKinematics(hand)
    rt = VectorRetargeter(hand, scale=1.0, solves_per_frame=2)
    qs = robot_stream(hand, 150)
    errs = []
    for q in qs:
        v = kin.tip_vectors(q)
        rt.retarget(synthetic_keypoints(v))
        errs.append(np.linalg.norm(kin.tip_vectors(rt.q) - v, axis=1).max())
    assert max(errs[10:]) < 5e-5, max(errs[10:])


def test_inspire_couplings_hold():
    spec_rt = VectorRetargeter("inspire")
    jn = list(spec_rt.spec.joint_names)
    rng = np.random.default_rng(3)
    for _ in range(40):
        kp = keypoints(rng.uniform(-1.0, 2.0, 21), (_rot(rng), rng.normal(0, 1, 3)))
        spec_rt.retarget(kp)
        q = spec_rt.q
        for joint, src, k, off in spec_rt.spec.couplings:
            assert abs(q[jn.index(joint)] - k * q[jn.index(src)] - off) < 1e-6


@pytest.mark.parametrize("hand", HANDS)
def test_limits_respected_on_random_and_garbage_input(hand):
    rt = VectorRetargeter(hand)
    rng = np.random.default_rng(5)
    lo, hi = rt.act_lower, rt.act_upper
    for k in range(60):
        if k % 3 == 0:
            kp = rng.normal(0, 0.3, (21, 3))                      # nonsense keypoints, long vectors
        elif k % 3 == 1:
            kp = keypoints(rng.uniform(-2, 3, 21), (_rot(rng), rng.normal(0, 1, 3)))   # beyond human ROM
        else:
            kp = rng.normal(0, 0.05, (21, 3)) * 20.0
        ctrl = rt.retarget(kp, solves=int(rng.integers(1, 4)))
        assert ctrl.shape == (rt.spec.n_act,)
        assert np.all(ctrl >= lo) and np.all(ctrl <= hi)
        q = rt.q
        assert np.all(q >= rt.lower - 1e-9) and np.all(q <= rt.upper + 1e-9)
    before = rt.retarget(keypoints(np.zeros(21)))
    bad = keypoints(np.zeros(21))
    bad[8, 1] = np.nan
    assert np.array_equal(rt.retarget(bad), before)           # non-finite input holds the last output
    assert np.array_equal(rt.retarget(np.zeros((21, 3))), before)   # degenerate palm frame holds too


def test_scales_are_robot_over_human_lengths():
    s = finger_scales("inspire")
    assert s.shape == (5,) and np.all((s > 1.0) & (s < 1.5))      # the robot hands are larger than a human's
    rt = VectorRetargeter("inspire")
    kp = keypoints(np.zeros(21))
    v = rt.target_vectors(kp)
    assert np.allclose(np.linalg.norm(v, axis=1), HandKinematics("inspire").finger_lengths())


@pytest.mark.parametrize("hand", HANDS)
def test_human_posing_helper_round_trip(hand):
    """Robot synergy poses -> human params -> keypoints -> retarget (default scales) -> robot tips.
    Index and middle are matched to < 2 mm (measured ≤ 1.0 mm); every fingertip comes back within 10 mm (measured
    ≤ 7.7 mm, the xhand thumb, whose opened, opposed pose is beyond the human thumb's reach after
    scaling)."""
    kin = HandKinematics(hand)
    rt = VectorRetargeter(hand)
    o, c = np.asarray(kin.spec.open_ctrl), np.asarray(kin.spec.close_ctrl)
    p = None
    for a in np.linspace(0.0, 1.0, 5):
        ctrl = o + a * (c - o)
        p = human_params_from_robot(hand, ctrl, params0=p)
        fe = fit_error(hand, ctrl, p)
        assert fe[1] < 2e-3 and fe[2] < 2e-3, fe
        kp = keypoints(p)
        for _ in range(10):
            rt.retarget(kp)
        err = np.linalg.norm(rt.tip_vectors() - kin.tip_vectors(kin.full_q(ctrl)), axis=1)
        assert err.max() < 0.010, err


def test_filters():
    lp = LowPass(0.25)
    ys = [lp(np.array([float(k)])) for k in range(200)]
    assert abs((199 - ys[-1][0]) - lp.lag_frames()) < 1e-6          # ramp lag (1 - a) / a frames
    f = OneEuro(30.0, min_cutoff=1.0, beta=0.0)
    rng = np.random.default_rng(0)
    noise = rng.normal(0, 1.0, 300)
    out = np.array([f(np.array([x]))[0] for x in noise])
    assert out[50:].std() < 0.5 * noise[50:].std()                 # jitter is smoothed at rest
    rt = VectorRetargeter("inspire", output_filter=LowPass(0.5))
    a = rt.retarget(keypoints(np.zeros(21)))
    b = rt.retarget(keypoints(np.full(21, 0.8)))
    raw = rt._last_ctrl
    assert np.allclose(b, a + 0.5 * (raw - a))
