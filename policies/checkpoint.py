"""Self-describing checkpoints: everything needed to rebuild and run a policy lives in one file.

Keys of a checkpoint (``torch.save`` of a dict of plain python types and tensors, loadable with
``weights_only=True``): ``format``, ``config`` (DiffusionConfig as dict), ``variant``, ``model``,
``ema`` (or None), ``optimizer``, ``normalizer``, ``dataset_fingerprint``, ``package_version``,
``code_hash``, ``torch_version``, ``provenance`` (versions of mujoco, pin, placo, torch, numpy and the git
commit, :func:`benchmark.provenance.provenance`), ``step``, ``epoch``, ``steps_per_epoch``, ``total_steps``, ``seed``.
Files are written atomically (temporary file in the same folder, then ``os.replace``).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

import torch

from benchmark.provenance import package_version, provenance

from .diffusion.configuration import DiffusionConfig
from .diffusion.modeling import DiffusionPolicy
from .normalizer import Normalizer

FORMAT = "kinedex-bench/diffusion-policy/v1"


def code_hash() -> str:
    """sha256 (16 hex digits) of the ``policies`` package sources: which code wrote a checkpoint."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parent
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes())
    return h.hexdigest()[:16]


def save_checkpoint(path: str | os.PathLike, payload: dict[str, Any]) -> Path:
    """Write ``payload`` (plus format and version fields) atomically to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "package_version": package_version(),
        "code_hash": code_hash(),
        "torch_version": str(torch.__version__),
        "provenance": provenance(),
        **payload,
    }
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        torch.save(payload, tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def read_checkpoint(path: str | os.PathLike, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    ckpt = torch.load(Path(path), map_location=map_location, weights_only=True)
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
        raise ValueError(f"{path} is not a {FORMAT} checkpoint")
    return ckpt


def load_policy(path: str | os.PathLike, device: str | torch.device = "cpu", use_ema: bool = True) -> DiffusionPolicy:
    """Rebuild the policy of a checkpoint (EMA weights when present and ``use_ema``), in eval mode.

    ``policy.checkpoint_info`` holds the checkpoint's metadata (variant, step, fingerprint, ...).
    """
    ckpt = read_checkpoint(path, map_location=device)
    policy = DiffusionPolicy(DiffusionConfig.from_dict(ckpt["config"]), Normalizer.from_state_dict(ckpt["normalizer"]))
    weights = ckpt["ema"]["model"] if use_ema and ckpt.get("ema") is not None else ckpt["model"]
    policy.load_state_dict(weights)
    policy.to(device).eval()
    policy.checkpoint_info = {
        k: ckpt.get(k)
        for k in ("variant", "step", "epoch", "dataset_fingerprint", "package_version", "code_hash", "seed",
                  "provenance")
    }
    policy.checkpoint_info["metadata"] = dict(ckpt.get("metadata") or {})
    return policy
