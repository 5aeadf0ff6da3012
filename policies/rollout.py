"""Run one closed-loop episode of a policy in a gymnasium environment of the benchmark.

Environment contract: ``obs, info = env.reset(seed=seed)``; ``obs, reward, terminated, truncated,
info = env.step(action)``; ``obs`` a dict with the simulator's observation keys; ``info["status"]``
is ``"running"``, ``"success"`` or a failure reason; ``info["fingertip_force"]`` the sensed
fingertip forces, (5,) normal forces or (5, 3) vectors (reduced to their norm). Force control on or
off is chosen when the caller creates ``env``; the result only records ``variant.force_control``.
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np

from .base import Policy
from .ensembling import TemporalEnsembler
from .variants import Variant, get_variant


def _sensed(force) -> np.ndarray:
    f = np.asarray(force, dtype=np.float32)
    return np.linalg.norm(f, axis=-1) if f.ndim == 2 else f.reshape(-1)


def run_policy_episode(
    env,
    policy: Policy,
    variant: str | Variant,
    seed: int,
    max_steps: int,
    ensembler: TemporalEnsembler | None = None,
    obs_horizon: int | None = None,
    n_action_steps: int | None = None,
    n_force_dims: int = 5,
) -> dict:
    """Roll ``policy`` out for at most ``max_steps`` steps.

    With an ``ensembler`` a chunk is predicted every step and the ensembled action executed;
    without, a chunk is predicted every ``n_action_steps`` steps (default: the policy config's
    ``n_action_steps``, else 1) and its rows executed in turn.
    The last ``n_force_dims`` action dims are the predicted fingertip normal forces.
    Returns ``success`` (bool), ``failure_reason`` (None on success; else the env's status, or
    ``"terminated"``/``"truncated"``/``"timeout"`` when it gave none), ``steps``, ``duration_s``,
    ``predicted_force`` (T, 5), ``sensed_force`` (T, 5), ``actions`` (T, A), ``seed``, ``variant``,
    ``force_control``.
    """
    variant = get_variant(variant)
    if obs_horizon is None:  # the policy's own history length, else Diffusion Policy's 2
        obs_horizon = getattr(getattr(policy, "config", None), "obs_horizon", 2)
    if n_action_steps is None:
        n_action_steps = getattr(getattr(policy, "config", None), "n_action_steps", 1)
    t0 = time.perf_counter()
    if hasattr(policy, "reset"):
        policy.reset(seed=seed)
    if ensembler is not None:
        ensembler.reset()
    obs, info = env.reset(seed=seed)
    history = deque([obs] * obs_horizon, maxlen=obs_horizon)  # padded with the first frame
    actions, sensed = [], []
    status, chunk, terminated, truncated = "running", None, False, False
    for t in range(max_steps):
        if ensembler is not None:
            action = ensembler.step(policy.predict(list(history)))
        else:
            if t % n_action_steps == 0:
                chunk = policy.predict(list(history))
            action = np.asarray(chunk[t % n_action_steps], dtype=np.float32)
        obs, _reward, terminated, truncated, info = env.step(action)
        history.append(obs)
        actions.append(np.asarray(action, dtype=np.float32))
        sensed.append(_sensed(info.get("fingertip_force", obs.get("fingertip_force", np.zeros(n_force_dims)))))
        status = info.get("status", "running")
        if status != "running" or terminated or truncated:
            break
    success = status == "success"
    if success:
        reason = None
    elif status != "running":
        reason = str(status)
    else:  # the env ended the episode without a verdict, or the step budget ran out
        reason = "terminated" if terminated else "truncated" if truncated else "timeout"
    acts = np.stack(actions) if actions else np.zeros((0, 0), np.float32)
    return {
        "success": bool(success),
        "failure_reason": reason,
        "steps": int(len(actions)),
        "duration_s": time.perf_counter() - t0,
        "predicted_force": acts[:, -n_force_dims:] if len(actions) else np.zeros((0, n_force_dims), np.float32),
        "sensed_force": np.stack(sensed) if sensed else np.zeros((0, n_force_dims), np.float32),
        "actions": acts,
        "seed": int(seed),
        "variant": variant.name,
        "force_control": bool(variant.force_control),
    }
