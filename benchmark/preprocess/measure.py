"""Measuring inpainting quality: the one workflow behind the pipeline's ``quality`` stage,
``kinedex-bench preprocess`` and ``tools/inpainting_quality.py``.

For one episode: segment and inpaint every view (:func:`benchmark.preprocess.preprocess_episode`,
the same call preprocessing makes), then compare with the context's clean re-render and operator
masks (:func:`benchmark.preprocess.quality.evaluate_episode`). The context is a
:class:`benchmark.preprocess.base.PreprocessContext` made by the caller (the recorded episode
replayed in its simulator: ``collectors.replay.SimReplayContext``), so this module needs no
collector.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from . import preprocess_episode
from .quality import aggregate_episodes, evaluate_episode

VIEWS = ("front", "wrist")
#: the metrics of a row, in the column order of ``inpainting_quality.csv``
ROW_METRICS = ("psnr_masked", "ssim_masked", "psnr_full", "ssim_full", "mask_iou")


def measure_episode(frames_by_view: Mapping[str, np.ndarray], segmenter, inpainter, ctx
                    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict]:
    """``(inpainted, masks, result)`` for one episode; ``result`` as :func:`evaluate_episode`'s."""
    filled, masks = preprocess_episode(frames_by_view, segmenter, inpainter, ctx)
    clean = {v: ctx.render_clean(v) for v in frames_by_view}
    oracle = {v: ctx.operator_mask(v) for v in frames_by_view}
    return filled, masks, evaluate_episode(frames_by_view, clean, masks, oracle, filled)


def quality_rows(results: Iterable[dict], views=VIEWS, **labels) -> list[dict]:
    """One row per view: ``labels``, ``view``, the frame-weighted metrics, ``frames``."""
    agg = aggregate_episodes(list(results))
    return [{**labels, "view": v, **{m: float(agg[m][v]) for m in ROW_METRICS}, "frames": int(agg["n_frames"][v])}
            for v in views]
