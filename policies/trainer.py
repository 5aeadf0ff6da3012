"""The one trainer every variant uses: AdamW, cosine LR with warm-up, EMA, hooks, resumable.

Determinism: the weights are initialised from ``seed``; the batch order of epoch e is the
permutation drawn from ``numpy.random.default_rng([seed, e])``; the diffusion noise and timesteps
of step s come from a CPU ``torch.Generator`` seeded with ``(seed, s)``; the learning rate is a pure
function of the step. A run resumed from a checkpoint therefore retraces the uninterrupted run's
loss trajectory (same device and thread count), not just its step count.

Outputs in ``out_dir``: ``last.pt`` (see :mod:`policies.checkpoint`), ``train_log.jsonl``
(one JSON object per logged step: step, epoch, loss, lr, ema_decay, elapsed_s) and, with
``val_episodes`` held out, ``val_log.jsonl`` (step, epoch, val_loss after every epoch).
Hooks: ``on_step(trainer, info)``, ``on_epoch(trainer, info)``, ``on_checkpoint(trainer, info)``;
a hook may set ``trainer.should_stop = True`` to end training after the current step.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from .checkpoint import read_checkpoint, save_checkpoint
from .data import SequenceDataset, dataset_fingerprint, object_relative, proprio_dim, select_variant_images
from .diffusion.configuration import DiffusionConfig
from .diffusion.modeling import DiffusionPolicy
from .ema import EMA
from .normalizer import Normalizer
from .variants import Variant, get_variant

Hook = Callable[["Trainer", dict], None]
_RESUMABLE_CHANGES = {"max_steps", "num_epochs", "preset"}  # may differ between a run and its resume


def lr_at(step: int, base_lr: float, warmup: int, total: int, schedule: str = "cosine") -> float:
    """Linear warm-up over ``warmup`` steps, then (``cosine``) half a cosine from ``base_lr`` to 0 at
    ``total`` or (``constant``) ``base_lr``."""
    if step < warmup:
        return base_lr * (step + 1) / warmup
    if schedule == "constant":
        return base_lr
    progress = (step - warmup) / max(1, total - warmup)
    return base_lr * 0.5 * (1 + math.cos(math.pi * min(1.0, progress)))


def split_episodes(arrays: Mapping[str, np.ndarray], episode_ends, n_val: int):
    """The last ``n_val`` episodes of a replay buffer held out: (train arrays, train ends, None or
    (val arrays, val ends)); the normaliser and the batches see only the training part."""
    ends = np.asarray(episode_ends, dtype=np.int64)
    if n_val <= 0:
        return arrays, ends, None
    if n_val >= len(ends):
        raise ValueError(f"val_episodes={n_val} leaves no training episode of {len(ends)}")
    cut = int(ends[-n_val - 1])
    train = {k: v[:cut] for k, v in arrays.items()}
    val = {k: v[cut:] for k, v in arrays.items()}
    return train, ends[:-n_val], (val, ends[-n_val:] - cut)


def relative_chunks(dataset: SequenceDataset) -> np.ndarray:
    """Every sample's action chunk with its current ee_pose subtracted from the first 6 dims,
    flattened to (samples * Ta, A): the values a ``relative_actions`` policy predicts."""
    n, ta = len(dataset), dataset.action_horizon
    i = np.arange(n)
    rows = np.clip(i[:, None] + np.arange(ta)[None], dataset._start[:, None], dataset._end[:, None] - 1)
    act = np.asarray(dataset.arrays["action"], dtype=np.float32)[rows]            # (n, Ta, A)
    act[..., :6] -= np.asarray(dataset.arrays["ee_pose"], dtype=np.float32)[i][:, None, :6]
    return act.reshape(n * ta, -1)


def task_object_dims(task: str | None, hand: str | None = None) -> tuple[int, ...]:
    """Where each object's position starts in ``task``'s object_state (:meth:`benchmark.tasks.Task.state_layout`,
    read from a reset scene): what ``DiffusionConfig.object_relative`` subtracts the tcp from."""
    if not task:
        raise ValueError("object_relative needs the task's name in the trainer's metadata, or config.object_pos_dims")
    import benchmark

    env = benchmark.make(task, hand=hand or "xhand", seed=0, render=False)
    try:
        return env.task.state_layout(env.world.model, env.world.data)
    finally:
        env.close()


def _hooks(h: Hook | Sequence[Hook] | None) -> list[Hook]:
    return [] if h is None else [h] if callable(h) else list(h)


@dataclass
class TrainResult:
    checkpoint_path: Path
    log_path: Path
    step: int
    epoch: int
    losses: list[float] = field(default_factory=list)  # of the steps run by this call


class Trainer:
    def __init__(
        self,
        config: DiffusionConfig,
        arrays: Mapping[str, np.ndarray],
        episode_ends: Sequence[int] | np.ndarray,
        out_dir: str | Path,
        variant: str | Variant = "full",
        *,
        seed: int = 0,
        device: str | torch.device = "cpu",
        max_steps: int | None = None,
        num_epochs: int | None = None,
        checkpoint_every: int = 1000,
        log_every: int = 1,
        num_workers: int = 0,
        progress: bool = True,
        on_step: Hook | Sequence[Hook] | None = None,
        on_epoch: Hook | Sequence[Hook] | None = None,
        on_checkpoint: Hook | Sequence[Hook] | None = None,
        metadata: Mapping | None = None,
        val_episodes: int = 0,
    ):
        self.variant = get_variant(variant)
        #: JSON-serialisable facts about the data (task, hand, collector, image size, ...) saved in
        #: every checkpoint so that evaluation needs nothing but the checkpoint
        self.metadata = dict(metadata or {})
        cfg = self.variant.apply(config)
        cfg = cfg.replace(max_steps=max_steps if max_steps is not None else cfg.max_steps,
                          num_epochs=num_epochs if num_epochs is not None else cfg.num_epochs)  # fmt: skip
        arrays = select_variant_images(arrays, self.variant.inpainting, cfg.cameras)
        if cfg.object_relative and not cfg.object_pos_dims:
            cfg = cfg.replace(object_pos_dims=task_object_dims(self.metadata.get("task"), self.metadata.get("hand")))
        self.config = cfg.with_data_dims(int(arrays["action"].shape[-1]),
                                         proprio_dim(arrays, cfg.proprio_keys) + cfg.object_rel_dim)
        cfg = self.config
        arrays, episode_ends, val = split_episodes(arrays, episode_ends, val_episodes)
        self.dataset = SequenceDataset(arrays, episode_ends, cfg.obs_keys, cfg.obs_horizon, cfg.action_horizon)
        self.val_dataset = None if val is None else SequenceDataset(*val, cfg.obs_keys, cfg.obs_horizon,
                                                                     cfg.action_horizon)
        self.fingerprint = dataset_fingerprint(self.dataset.arrays, self.dataset.episode_ends)
        self.out_dir = Path(out_dir)
        self.checkpoint_path, self.log_path = self.out_dir / "last.pt", self.out_dir / "train_log.jsonl"
        self.val_log_path = self.out_dir / "val_log.jsonl"
        self.seed, self.device = int(seed), torch.device(device)
        self.checkpoint_every, self.log_every = checkpoint_every, log_every
        self.num_workers, self.progress = num_workers, progress
        self.hooks = {"step": _hooks(on_step), "epoch": _hooks(on_epoch), "checkpoint": _hooks(on_checkpoint)}

        self.steps_per_epoch = max(1, len(self.dataset) // cfg.batch_size)
        self.total_steps = cfg.max_steps if cfg.max_steps is not None else cfg.num_epochs * self.steps_per_epoch
        torch.manual_seed(self.seed)
        robust = None
        if cfg.force_range_percentile is not None:   # the action layout ends with the fingertip forces
            robust = {"action": (range(cfg.action_dim - cfg.n_fingers, cfg.action_dim), cfg.force_range_percentile)}
        stats = {k: self.dataset.arrays[k] for k in (*cfg.obs_keys, "action")}
        if cfg.object_rel_dim:
            stats["object_rel"] = object_relative(np.asarray(stats["object_state"]), np.asarray(stats["ee_pose"]),
                                                  cfg.object_pos_dims)
        if cfg.relative_actions:   # the statistics of what the network predicts: chunks relative to now
            stats["action"] = relative_chunks(self.dataset)
        normalizer = Normalizer.from_arrays(stats,
                                            min_range={k: cfg.proprio_min_range
                                                       for k in (*cfg.proprio_keys, "object_rel")},
                                            robust_range=robust)
        self.policy = DiffusionPolicy(cfg, normalizer).to(self.device)
        self.optimizer = torch.optim.AdamW(
            self.policy.parameters(), lr=cfg.lr, betas=tuple(cfg.betas), weight_decay=cfg.weight_decay
        )
        self.ema = None
        if cfg.use_ema:
            self.ema = EMA(self.policy, cfg.ema_power, cfg.ema_inv_gamma, cfg.ema_min_decay,
                           cfg.ema_max_decay, cfg.ema_update_after_step)  # fmt: skip
        self.step, self.should_stop = 0, False

    @property
    def epoch(self) -> int:
        return self.step // self.steps_per_epoch

    @property
    def inference_policy(self) -> DiffusionPolicy:
        """The weights evaluation uses: the EMA copy when EMA is on (what ``load_policy`` returns)."""
        return self.ema.model if self.ema is not None else self.policy

    # --- checkpoints -------------------------------------------------------------------------------
    def save_checkpoint(self, path: str | Path | None = None) -> Path:
        path = save_checkpoint(path or self.checkpoint_path, {
            "config": self.config.to_dict(), "variant": self.variant.name, "seed": self.seed,
            "model": self.policy.state_dict(), "ema": self.ema.state_dict() if self.ema else None,
            "optimizer": self.optimizer.state_dict(), "normalizer": self.policy.normalizer.state_dict(),
            "dataset_fingerprint": self.fingerprint, "step": self.step, "epoch": self.epoch,
            "steps_per_epoch": self.steps_per_epoch, "total_steps": self.total_steps,
            "metadata": self.metadata,
        })  # fmt: skip
        self._call("checkpoint", {"path": str(path), "step": self.step, "epoch": self.epoch})
        return path

    def load_checkpoint(self, path: str | Path) -> None:
        """Restore weights, EMA, optimizer and step of a checkpoint of the same run."""
        ckpt = read_checkpoint(path, map_location=self.device)
        if ckpt["variant"] != self.variant.name:
            raise ValueError(f"checkpoint is of variant {ckpt['variant']!r}, not {self.variant.name!r}")
        if ckpt["dataset_fingerprint"] != self.fingerprint:
            raise ValueError("checkpoint was trained on different data (dataset fingerprint differs)")
        mine = self.config.to_dict()
        diff = sorted(k for k, v in ckpt["config"].items() if k not in _RESUMABLE_CHANGES and mine.get(k) != v)
        if diff:
            raise ValueError(f"checkpoint config differs in {diff}")
        self.policy.load_state_dict(ckpt["model"])
        self.policy.normalizer = Normalizer.from_state_dict(ckpt["normalizer"])
        self.optimizer.load_state_dict(ckpt["optimizer"])
        if self.ema is not None and ckpt["ema"] is not None:
            self.ema.load_state_dict(ckpt["ema"])
            self.ema.model.normalizer = self.policy.normalizer
        self.step = int(ckpt["step"])

    # --- training ----------------------------------------------------------------------------------
    def _call(self, kind: str, info: dict) -> None:
        for hook in self.hooks[kind]:
            hook(self, info)

    def _loader(self, epoch: int, first_batch: int) -> torch.utils.data.DataLoader:
        n, bs = len(self.dataset), self.config.batch_size
        perm = np.random.default_rng([self.seed, epoch]).permutation(n)
        batches = [perm[b * bs : (b + 1) * bs].tolist() for b in range(first_batch, self.steps_per_epoch)]
        return torch.utils.data.DataLoader(self.dataset, batch_sampler=batches, num_workers=self.num_workers)

    def _prepare_log(self, resumed: bool) -> None:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        for path in (self.log_path,) + ((self.val_log_path,) if self.val_dataset is not None else ()):
            kept = []
            if resumed and path.exists():  # drop lines logged after the checkpoint we resume from
                kept = [ln for ln in path.read_text().splitlines() if ln and json.loads(ln)["step"] <= self.step]
            path.write_text("".join(ln + "\n" for ln in kept))

    def train_step(self, batch: Mapping[str, torch.Tensor]) -> tuple[float, float]:
        cfg = self.config
        lr = lr_at(self.step, cfg.lr, cfg.warmup_steps, self.total_steps, cfg.lr_scheduler)
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        gen = torch.Generator().manual_seed(self.seed * 1_000_003 + self.step)
        self.policy.train()
        loss = self.policy.compute_loss(batch, generator=gen)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if cfg.grad_clip_norm:
            torch.nn.utils.clip_grad_norm_(self.policy.parameters(), cfg.grad_clip_norm)
        self.optimizer.step()
        if self.ema is not None:
            self.ema.step(self.policy)
        self.step += 1
        return float(loss.detach()), lr

    @torch.no_grad()
    def validation_loss(self, batch_size: int | None = None) -> float:
        """The training loss of the weights evaluation uses (EMA when on), in eval mode, on every
        sample of the held-out episodes, with fixed noise and timesteps (the same at every call):
        curves of it are comparable across epochs and runs, and it rises when the demos are memorised."""
        if self.val_dataset is None:
            raise ValueError("no held-out episodes: pass val_episodes > 0")
        policy, bs = self.inference_policy, batch_size or self.config.batch_size
        was_training = policy.training
        policy.eval()
        total, n = 0.0, len(self.val_dataset)
        try:
            for b, start in enumerate(range(0, n, bs)):
                rows = range(start, min(start + bs, n))
                batch = torch.utils.data.default_collate([self.val_dataset[i] for i in rows])
                gen = torch.Generator().manual_seed(1_000_003 * (self.seed + 1) + b)
                total += float(policy.compute_loss(batch, generator=gen)) * len(batch["action"])
        finally:
            policy.train(was_training)
        return total / n

    def train(self, resume: bool = False) -> TrainResult:
        """Train to ``total_steps``; ``resume`` continues from ``out_dir/last.pt`` when it exists."""
        resumed = resume and self.checkpoint_path.exists()
        if resumed:
            self.load_checkpoint(self.checkpoint_path)
        self._prepare_log(resumed)
        self.should_stop, losses, t0 = False, [], time.perf_counter()
        bar = tqdm(total=self.total_steps, initial=self.step, file=sys.stderr, disable=not self.progress,
                   desc=f"train {self.variant.name}", dynamic_ncols=True)  # fmt: skip
        with bar, self.log_path.open("a") as log:
            while self.step < self.total_steps and not self.should_stop:
                epoch, epoch_losses = self.epoch, []
                for batch in self._loader(epoch, self.step % self.steps_per_epoch):
                    loss, lr = self.train_step(batch)
                    losses.append(loss)
                    epoch_losses.append(loss)
                    info = {"step": self.step, "epoch": epoch, "loss": loss, "lr": lr,
                            "ema_decay": self.ema.decay if self.ema else None,
                            "elapsed_s": round(time.perf_counter() - t0, 3)}  # fmt: skip
                    if self.step % self.log_every == 0 or self.step == self.total_steps:
                        log.write(json.dumps(info) + "\n")
                        log.flush()
                    bar.update(1)
                    bar.set_postfix(loss=f"{loss:.4f}")
                    self._call("step", info)
                    if self.step % self.checkpoint_every == 0 and self.step < self.total_steps:
                        self.save_checkpoint()
                    if self.step >= self.total_steps or self.should_stop:
                        break
                if self.step % self.steps_per_epoch == 0 and epoch_losses:
                    info = {"epoch": epoch, "step": self.step, "mean_loss": float(np.mean(epoch_losses))}
                    if self.val_dataset is not None:
                        info["val_loss"] = self.validation_loss()
                        with self.val_log_path.open("a") as vlog:
                            vlog.write(json.dumps({"step": self.step, "epoch": epoch, "val_loss": info["val_loss"]})
                                       + "\n")
                    self._call("epoch", info)
        path = self.save_checkpoint()
        return TrainResult(path, self.log_path, self.step, self.epoch, losses)
