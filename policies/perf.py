"""Policy speed figures for ``make perf``: DDIM inference per chunk and training throughput.

``perf_policy()`` runs on one CPU thread (restored afterwards) on synthetic xhand-shaped data
(A = 23, J = 12) and returns plain numbers:
    {"threads", "device", "torch",
     "quick": {"params", "image_shape", "infer_ms_per_chunk", "infer_ms_all", "train_batch",
               "train_samples_per_s"},
     "paper": {"params", "image_shape", "train_batch", "train_samples_per_s"[, "infer_ms_per_chunk"]}}
Inference is one ``predict_chunk`` (batch 1, 16 DDIM steps), median over ``repeats`` after a warm-up.
"""

from __future__ import annotations

import statistics
import tempfile
import time

import numpy as np
import torch

from .diffusion.configuration import make_config
from .trainer import Trainer


def _synthetic(hw: tuple[int, int], steps: int, n_joints: int = 12, seed: int = 0):
    rng = np.random.default_rng(seed)
    h, w = hw
    arrays = {
        "front_rgb": rng.integers(0, 256, (steps, h, w, 3), dtype=np.uint8),
        "wrist_rgb": rng.integers(0, 256, (steps, h, w, 3), dtype=np.uint8),
        "tactile": np.abs(rng.normal(size=(steps, 5, 120, 3))).astype(np.float32),
        "ee_pose": rng.normal(size=(steps, 6)).astype(np.float32),
        "hand_qpos": rng.normal(size=(steps, n_joints)).astype(np.float32),
        "action": rng.normal(size=(steps, 6 + n_joints + 5)).astype(np.float32),
    }
    return arrays, np.array([steps])


def _measure(preset: str, batch: int, train_steps: int, infer_repeats: int) -> dict:
    cfg = make_config(preset, batch_size=batch)
    arrays, ends = _synthetic(cfg.image_shape, max(batch, 4))
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(cfg, arrays, ends, tmp, max_steps=train_steps + 1, progress=False)
    out = {
        "params": sum(p.numel() for p in trainer.policy.parameters()),
        "image_shape": list(cfg.image_shape),
    }
    batch_t = next(iter(trainer._loader(0, 0)))
    trainer.train_step(batch_t)  # warm-up
    t0 = time.perf_counter()
    for _ in range(train_steps):
        trainer.train_step(batch_t)
    out["train_batch"] = batch
    out["train_samples_per_s"] = batch * train_steps / (time.perf_counter() - t0)
    if infer_repeats:
        policy = trainer.inference_policy
        hist = [{k: v[i] for k, v in arrays.items() if k != "action"} for i in (0, 1)]
        policy.predict_chunk(hist, seed=0)  # warm-up
        times = []
        for r in range(infer_repeats):
            t0 = time.perf_counter()
            policy.predict_chunk(hist, seed=r)
            times.append(1e3 * (time.perf_counter() - t0))
        out["infer_ms_per_chunk"] = statistics.median(times)
        out["infer_ms_all"] = times
    return out


def perf_policy(
    repeats: int = 5,
    train_steps: int = 3,
    quick_batch: int = 16,
    paper_batch: int = 2,
    include_paper: bool = True,
    paper_infer_repeats: int = 1,
    threads: int = 1,
) -> dict:
    """Measure the quick network (inference + training) and the paper network (training)."""
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        res = {"threads": threads, "device": "cpu", "torch": str(torch.__version__)}
        res["quick"] = _measure("quick", quick_batch, train_steps, repeats)
        if include_paper:
            res["paper"] = _measure("paper", paper_batch, max(1, train_steps - 1), paper_infer_repeats)
        return res
    finally:
        torch.set_num_threads(old)


if __name__ == "__main__":
    import json

    print(json.dumps(perf_policy(), indent=2, default=float))
