"""Preprocessing quality: PSNR / SSIM of inpainted frames against the clean render, mask IoU.

Conventions (all per camera view, pooled over the whole episode):

* PSNR (dB, peak 255): ``10 log10(255^2 / MSE)``, MSE over all channels of the pixels considered.
  ``inf`` for identical pixels, ``nan`` when no pixel is considered (e.g. an empty mask).
* SSIM: Wang et al. 2004 with an 11x11 Gaussian window (sigma 1.5), K1 = 0.01, K2 = 0.03, computed
  per RGB channel (reflected borders, so the map is full size) and averaged over channels; the masked
  SSIM is the mean of the SSIM map over the masked pixels, the full one its mean over all pixels.
* Mask IoU: ``|A & B| / |A | B|`` over all frames; both empty -> 1.0.

Masked metrics use the region ``masks | oracle_masks`` (when the oracle is given): operator pixels a
segmenter missed stay in the frame and count as errors.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import cv2
import numpy as np

from .base import check_frames, check_masks

__all__ = [
    "METRICS",
    "aggregate_episodes",
    "evaluate_episode",
    "mask_iou",
    "psnr",
    "ssim",
    "ssim_map",
]

METRICS = ("psnr_masked", "psnr_full", "ssim_masked", "ssim_full", "mask_iou")

_SSIM_WIN, _SSIM_SIGMA, _K1, _K2 = 11, 1.5, 0.01, 0.03


def _as_stack(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    return a[None] if a.ndim == 3 else a


def psnr(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None, data_range: float = 255.0) -> float:
    """PSNR in dB between two ``(H,W,3)`` / ``(T,H,W,3)`` images, over ``mask`` (same leading shape)."""
    a, b = _as_stack(a), _as_stack(b)
    if a.shape != b.shape:
        raise ValueError(f"psnr: shapes differ, {a.shape} vs {b.shape}")
    diff = a.astype(np.float64) - b.astype(np.float64)
    sq = (diff * diff).sum(axis=-1)  # (T, H, W), summed over channels
    if mask is not None:
        mask = _as_stack(mask) if np.ndim(mask) == 2 else np.asarray(mask)
        if mask.shape != sq.shape:
            raise ValueError(f"psnr: mask shape {mask.shape} does not match images {a.shape}")
        n = int(mask.sum())
        total = float(sq[mask].sum())
    else:
        n = sq.size
        total = float(sq.sum())
    if n == 0:
        return math.nan
    mse = total / (n * a.shape[-1])
    return math.inf if mse == 0 else 10.0 * math.log10(data_range**2 / mse)


def ssim_map(a: np.ndarray, b: np.ndarray, data_range: float = 255.0) -> np.ndarray:
    """Gaussian-window SSIM map, channel-averaged: ``(T,H,W,3)`` -> ``(T,H,W)`` (or ``(H,W)``)."""
    squeeze = np.asarray(a).ndim == 3
    a, b = _as_stack(a), _as_stack(b)
    if a.shape != b.shape:
        raise ValueError(f"ssim: shapes differ, {a.shape} vs {b.shape}")
    c1, c2 = (_K1 * data_range) ** 2, (_K2 * data_range) ** 2
    out = np.empty(a.shape[:3], np.float64)

    def blur(x):
        return cv2.GaussianBlur(x, (_SSIM_WIN, _SSIM_WIN), _SSIM_SIGMA, borderType=cv2.BORDER_REFLECT)

    for t in range(len(a)):
        x, y = a[t].astype(np.float32), b[t].astype(np.float32)
        mx, my = blur(x), blur(y)
        sxx = blur(x * x) - mx * mx
        syy = blur(y * y) - my * my
        sxy = blur(x * y) - mx * my
        num = (2 * mx * my + c1) * (2 * sxy + c2)
        den = (mx * mx + my * my + c1) * (sxx + syy + c2)
        s = (num / den).reshape(*a.shape[1:3], -1)
        out[t] = s.mean(axis=-1)
    return out[0] if squeeze else out


def ssim(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None, data_range: float = 255.0) -> float:
    """Mean SSIM map, over ``mask`` if given; ``nan`` for an empty mask."""
    m = ssim_map(a, b, data_range)
    if mask is None:
        return float(m.mean())
    mask = np.asarray(mask, bool)
    if mask.shape != m.shape:
        raise ValueError(f"ssim: mask shape {mask.shape} does not match images {np.shape(a)}")
    return float(m[mask].mean()) if mask.any() else math.nan


def mask_iou(pred: np.ndarray, target: np.ndarray) -> float:
    """IoU of two bool masks of equal shape, pooled over all frames; both empty -> 1.0."""
    pred, target = np.asarray(pred, bool), np.asarray(target, bool)
    if pred.shape != target.shape:
        raise ValueError(f"mask_iou: shapes differ, {pred.shape} vs {target.shape}")
    union = int((pred | target).sum())
    return 1.0 if union == 0 else int((pred & target).sum()) / union


def evaluate_episode(
    frames_by_view: Mapping[str, np.ndarray],
    clean_by_view: Mapping[str, np.ndarray] | None,
    masks_by_view: Mapping[str, np.ndarray],
    oracle_masks_by_view: Mapping[str, np.ndarray] | None,
    inpainted_by_view: Mapping[str, np.ndarray],
) -> dict[str, dict[str, float]]:
    """Quality of one episode's preprocessing, per view.

    Returns ``{"psnr_masked", "psnr_full", "ssim_masked", "ssim_full", "mask_iou"}`` each mapping
    view -> value, plus ``"n_frames"`` (view -> T, the weights :func:`aggregate_episodes` uses).
    Image metrics compare ``inpainted`` with ``clean`` (``nan`` when there is no clean render for the
    view); ``mask_iou`` compares ``masks`` with ``oracle_masks`` (``nan`` without an oracle).
    """
    res: dict[str, dict[str, float]] = {k: {} for k in (*METRICS, "n_frames")}
    clean_by_view = clean_by_view or {}
    oracle_by_view = oracle_masks_by_view or {}
    for view, frames in frames_by_view.items():
        check_frames(frames, f"frames[{view!r}]")
        masks = check_masks(np.asarray(masks_by_view[view]), frames, f"masks[{view!r}]")
        out = check_frames(np.asarray(inpainted_by_view[view]), f"inpainted[{view!r}]")
        if out.shape != frames.shape:
            raise ValueError(f"inpainted[{view!r}]: expected shape {frames.shape}, got {out.shape}")
        oracle = oracle_by_view.get(view)
        region = masks
        if oracle is not None:
            oracle = check_masks(np.asarray(oracle), frames, f"oracle_masks[{view!r}]")
            region = masks | oracle
            res["mask_iou"][view] = mask_iou(masks, oracle)
        else:
            res["mask_iou"][view] = math.nan
        clean = clean_by_view.get(view)
        if clean is not None:
            clean = check_frames(np.asarray(clean), f"clean[{view!r}]")
            if clean.shape != frames.shape:
                raise ValueError(f"clean[{view!r}]: expected shape {frames.shape}, got {clean.shape}")
            smap = ssim_map(out, clean)
            res["psnr_masked"][view] = psnr(out, clean, region)
            res["psnr_full"][view] = psnr(out, clean)
            res["ssim_masked"][view] = float(smap[region].mean()) if region.any() else math.nan
            res["ssim_full"][view] = float(smap.mean())
        else:
            for k in ("psnr_masked", "psnr_full", "ssim_masked", "ssim_full"):
                res[k][view] = math.nan
        res["n_frames"][view] = int(len(frames))
    return res


def aggregate_episodes(results: Iterable[Mapping[str, Mapping[str, float]]]) -> dict[str, dict[str, float]]:
    """Frame-weighted mean over episodes of :func:`evaluate_episode` results, per metric and view.

    ``nan`` entries (nothing to measure) are skipped; an ``inf`` PSNR makes the mean ``inf``.
    ``"n_frames"`` becomes the total number of frames per view.
    """
    sums: dict[str, dict[str, float]] = {k: {} for k in METRICS}
    weights: dict[str, dict[str, float]] = {k: {} for k in METRICS}
    frames: dict[str, float] = {}
    for r in results:
        n_by_view = r.get("n_frames", {})
        for view, n in n_by_view.items():
            frames[view] = frames.get(view, 0) + n
        for k in METRICS:
            for view, v in r.get(k, {}).items():
                n = n_by_view.get(view, 1)
                sums[k].setdefault(view, 0.0)
                weights[k].setdefault(view, 0.0)
                if v is None or (isinstance(v, float) and math.isnan(v)):
                    continue
                sums[k][view] += n * v
                weights[k][view] += n
    out: dict[str, dict[str, float]] = {
        k: {v: (sums[k][v] / weights[k][v] if weights[k][v] else math.nan) for v in sums[k]} for k in METRICS
    }
    out["n_frames"] = {v: int(n) for v, n in frames.items()}
    return out
