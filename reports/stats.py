"""Success-rate statistics: Wilson score intervals and grouped success summaries."""

from __future__ import annotations

import math
from collections.abc import Sequence

import pandas as pd

Z95 = 1.959963984540054  # two-sided 95% normal quantile


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for ``k`` successes in ``n`` trials, as fractions in [0, 1].

    ``n == 0`` gives ``(nan, nan)``. E.g. 0/20 -> (0, 0.161); 10/20 -> (0.299, 0.701).
    """
    k, n = int(k), int(n)
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    lo, hi = max(0.0, centre - half), min(1.0, centre + half)
    if k == 0:
        lo = 0.0
    if k == n:
        hi = 1.0
    return (lo, hi)


def format_success(k: int, n: int, decimals: int = 0) -> str:
    """``"k/N [lo–hi%]"``; ``"0/0"`` when there are no trials."""
    if n == 0:
        return "0/0"
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} [{100 * lo:.{decimals}f}–{100 * hi:.{decimals}f}%]"


SUMMARY_COLUMNS = ("trials", "successes", "rate", "ci_low", "ci_high", "median_duration_s", "mean_duration_s")


def success_summary(df: pd.DataFrame, by: Sequence[str] = ()) -> pd.DataFrame:
    """Successes per group of ``by`` columns of a trials table.

    Returns one row per group with the ``by`` columns plus ``trials``, ``successes``, ``rate``,
    ``ci_low``/``ci_high`` (Wilson 95%, fractions) and ``median_duration_s``/``mean_duration_s``
    over the *successful* trials of the group (NaN when none). ``by=()`` summarises everything.
    """
    by = list(by)
    for c in [*by, "success", "duration_s"]:
        if c not in df.columns:
            raise KeyError(f"success_summary: no column {c!r}")
    if df.empty:
        return pd.DataFrame(columns=[*by, *SUMMARY_COLUMNS])
    work = df[[*by, "success", "duration_s"]].copy()
    work["success"] = work["success"].astype(bool)
    work["_ok_duration"] = work["duration_s"].where(work["success"])
    if by:
        g = work.groupby(by, sort=True, dropna=False)
        out = g.agg(
            trials=("success", "size"),
            successes=("success", "sum"),
            median_duration_s=("_ok_duration", "median"),
            mean_duration_s=("_ok_duration", "mean"),
        ).reset_index()
    else:
        out = pd.DataFrame(
            {
                "trials": [len(work)],
                "successes": [int(work["success"].sum())],
                "median_duration_s": [work["_ok_duration"].median()],
                "mean_duration_s": [work["_ok_duration"].mean()],
            }
        )
    out["trials"] = out["trials"].astype("int64")
    out["successes"] = out["successes"].astype("int64")
    out["rate"] = out["successes"] / out["trials"]
    ci = [wilson_interval(k, n) for k, n in zip(out["successes"], out["trials"])]
    out["ci_low"] = [c[0] for c in ci]
    out["ci_high"] = [c[1] for c in ci]
    return out[[*by, *SUMMARY_COLUMNS]]
