"""How well the sensed fingertip force follows the policy's predicted force (the force-tracking figure).

``force_tracking_stats(predicted, sensed, threshold)`` takes one trial's (T, 5) predicted and sensed
fingertip normal forces (N; finger order thumb, index, middle, ring, pinky) and keeps only the
samples where the hand is meant to be in contact, ``predicted > threshold``:

* ``thumb``:   steps t with ``predicted[t, 0] > threshold``; Pearson r and mean |predicted - sensed|;
* ``overall``: every (step, finger) sample with ``predicted > threshold``, pooled.

``r`` is NaN when fewer than 3 samples remain or either side is constant (no correlation defined).
``aggregate_tracking(stats)`` summarises several trials: the mean and median of the per-trial r
(NaNs skipped) and the sample-weighted MAE.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

THUMB = 0


def pearson(x: np.ndarray, y: np.ndarray) -> float:
    """Pearson r; NaN with fewer than 3 samples or a constant side."""
    if len(x) < 3:
        return float("nan")
    dx, dy = x - x.mean(), y - y.mean()
    den = float(np.sqrt((dx * dx).sum() * (dy * dy).sum()))
    return float((dx * dy).sum() / den) if den > 1e-12 else float("nan")


def _pair(p: np.ndarray, s: np.ndarray) -> dict:
    return {
        "n": int(len(p)),
        "r": pearson(p, s),
        "mae": float(np.abs(p - s).mean()) if len(p) else float("nan"),
        "mean_predicted": float(p.mean()) if len(p) else float("nan"),
        "mean_sensed": float(s.mean()) if len(s) else float("nan"),
    }


def force_tracking_stats(predicted, sensed, threshold: float = 0.5) -> dict:
    """(T, 5) predicted and sensed normal forces -> {"thumb": {...}, "overall": {...}} with
    ``n`` (samples kept), ``r`` (Pearson), ``mae`` (N), ``mean_predicted``, ``mean_sensed``."""
    p = np.asarray(predicted, dtype=np.float64)
    s = np.asarray(sensed, dtype=np.float64)
    if p.ndim == 1:
        p, s = p[:, None], s[:, None]
    if p.shape != s.shape:
        raise ValueError(f"predicted {p.shape} and sensed {s.shape} differ in shape")
    contact = p > threshold
    thumb = contact[:, THUMB]
    return {
        "thumb": _pair(p[thumb, THUMB], s[thumb, THUMB]),
        "overall": _pair(p[contact], s[contact]),
        "threshold": float(threshold),
    }


def aggregate_tracking(stats: Sequence[dict]) -> dict:
    """Per-trial ``force_tracking_stats`` -> for thumb and overall: trials with a defined r,
    mean and median r over them, and the MAE weighted by each trial's sample count."""
    out = {}
    for part in ("thumb", "overall"):
        rs = np.array([st[part]["r"] for st in stats], dtype=np.float64)
        ns = np.array([st[part]["n"] for st in stats], dtype=np.float64)
        maes = np.array([st[part]["mae"] if st[part]["n"] else 0.0 for st in stats], dtype=np.float64)
        ok = np.isfinite(rs)
        out[part] = {
            "trials": int(len(stats)),
            "trials_with_r": int(ok.sum()),
            "r_mean": float(rs[ok].mean()) if ok.any() else float("nan"),
            "r_median": float(np.median(rs[ok])) if ok.any() else float("nan"),
            "mae": float((maes * ns).sum() / ns.sum()) if ns.sum() else float("nan"),
            "samples": int(ns.sum()),
        }
    return out
