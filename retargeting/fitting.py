"""Robot -> human posing: the human hand parameters whose fingertips match a robot hand
configuration (the inverse of vector retargeting, used to drive the simulated operator's hand)."""

from __future__ import annotations

import functools

import numpy as np

from .human_hand import (
    DEFAULT_HAND,
    PARAM_LOWER,
    PARAM_UPPER,
    RELAXED,
    HumanHandModel,
    finger_fk,
    finger_params,
    keypoints,
    tip_vectors,
)
from .vector import finger_scales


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
    kin = _hand_kin(hand) if isinstance(hand, str) else _hand_kin(hand.name)
    s = finger_scales(kin.spec, model) if scale is None else np.broadcast_to(np.asarray(scale, float), (5,))
    vh = tip_vectors(keypoints(params, model=model)) * np.asarray(s)[:, None]
    return np.linalg.norm(vh - kin.tip_vectors(kin.full_q(q_hand)), axis=1)


__all__ = ["fit_error", "human_params_from_robot"]
