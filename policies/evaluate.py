"""Evaluate a checkpoint: the one workflow behind the pipeline's eval stage, ``kinedex-bench eval``
and any tool, so that the same seeds in the same blocks give the same outcomes everywhere.

A checkpoint names its task, hand and image size (its metadata); the variant decides force
control. Trials run in lockstep blocks of ``batch`` (one fresh env per trial, batched DDIM
sampling, each trial seeded by its own seed: :func:`policies.rollout.run_policy_episodes`), executed
as the checkpoint's config says (``execution``: temporal ensembling at
:data:`ENSEMBLE_ADAPTATION_RATE`, or receding horizon), with the task's own time limit at the
policy rate unless ``max_s`` caps it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .checkpoint import load_policy
from .diffusion.configuration import EXECUTIONS
from .ensembling import TemporalEnsembler
from .rollout import run_policy_episodes
from .variants import Variant, get_variant

#: KineDex's "adaptation rate of -0.01": ACT's weights w_i = exp(-0.01 i) over the held chunks,
#: i = 0 the oldest (older predictions weigh slightly more; :mod:`policies.ensembling` has the formula)
ENSEMBLE_ADAPTATION_RATE = -0.01


@dataclass
class Evaluation:
    """What :func:`evaluate_checkpoint` ran: the checkpoint's task, hand and collector, the variant,
    and one result per seed (:func:`policies.rollout.run_policy_episode`'s dict), in seed order."""

    task: str
    hand: str
    collector: str
    variant: Variant
    seeds: list[int]
    runs: list[dict] = field(default_factory=list)

    @property
    def successes(self) -> int:
        return int(sum(r["success"] for r in self.runs))


def evaluate_checkpoint(checkpoint: str | os.PathLike, seeds: Sequence[int], variant: str | None = None,
                        batch: int | None = None, max_s: float | None = None, record: Sequence[str] = (),
                        wrap_env: Callable | None = None, on_block: Callable | None = None,
                        execution: str | None = None, n_action_steps: int | None = None) -> Evaluation:
    """Roll the checkpoint's policy out on ``seeds``.

    ``variant``: default the checkpoint's own; it must be evaluated with this kind of checkpoint
    (``no_force_control`` uses the ``full`` checkpoint). ``batch``: trials per lockstep block
    (default all at once). ``record``: observation keys kept per trial (``recorded`` in each result).
    ``wrap_env(env) -> env`` may instrument each env before its block (a video recorder, a probe);
    ``on_block(evaluation, seeds, envs)`` is called after each block, before its envs close.
    ``execution``: ``ensemble`` or ``receding`` instead of the checkpoint's own (the same weights
    executed another way); ``n_action_steps``: actions executed per chunk under ``receding`` instead
    of the config's.
    """
    import benchmark.env as E
    from benchmark.sim.world import POLICY_HZ

    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("no evaluation seeds")
    if batch is not None and batch < 1:
        raise ValueError("batch must be >= 1")
    policy = load_policy(checkpoint)
    info = policy.checkpoint_info
    meta = info.get("metadata") or {}
    if "task" not in meta:
        raise ValueError(f"{checkpoint} carries no task metadata (trained outside kinedex-bench?)")
    var = get_variant(variant or info["variant"])
    if var.checkpoint_variant != info["variant"]:
        raise ValueError(f"variant {var.name!r} is evaluated with a {var.checkpoint_variant!r} checkpoint, "
                         f"this one is {info['variant']!r}")
    out = Evaluation(meta["task"], meta["hand"], meta.get("collector", ""), var, seeds)
    ensembler = None   # receding horizon: the policy config's n_action_steps per chunk
    execution = execution or policy.config.execution
    if execution not in EXECUTIONS:
        raise ValueError(f"execution must be one of {EXECUTIONS}, got {execution!r}")
    if n_action_steps is not None and (execution != "receding"
                                       or not 1 <= n_action_steps <= policy.config.action_horizon):
        raise ValueError(f"n_action_steps applies to receding execution, 1 to the chunk's "
                         f"{policy.config.action_horizon} actions; got {n_action_steps} with {execution}")
    if execution == "ensemble":
        ensembler = lambda: TemporalEnsembler.from_adaptation_rate(ENSEMBLE_ADAPTATION_RATE)  # noqa: E731
    batch = batch or len(seeds)
    # frames only where something reads them (the state mode's policy has no camera)
    render = bool(policy.config.cameras) or any(k.endswith("_rgb") for k in record)
    for b in range(0, len(seeds), batch):
        block = seeds[b:b + batch]
        envs = [E.make(meta["task"], hand=meta["hand"], height=meta["height"], width=meta["width"],
                       force_control=var.force_control, render=render) for _ in block]
        if wrap_env is not None:
            envs = [wrap_env(env) for env in envs]
        limit = max_s or envs[0].task.params.max_duration_s
        out.runs += run_policy_episodes(envs, policy, var, block, max_steps=int(round(limit * POLICY_HZ)),
                                        record=record, make_ensembler=ensembler, n_action_steps=n_action_steps)
        if on_block is not None:
            on_block(out, block, envs)
        for env in envs:
            env.close()
    return out


def save_force_trace(path: str | os.PathLike, run: dict) -> Path:
    """A trial's predicted vs sensed fingertip normal forces: ``t`` (T,) s, ``predicted`` and
    ``sensed`` (T, 5) N, the layout the report's force-tracking table and figure read."""
    from benchmark.sim.world import POLICY_HZ

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, t=np.arange(len(run["sensed_force"])) / POLICY_HZ, predicted=run["predicted_force"],
                        sensed=run["sensed_force"])
    return path
