"""Operator removal before policy training: segment the operator's forearm/hands, then inpaint.

Per camera view, an episode is a ``(T, H, W, 3)`` uint8 RGB frame stack; masks are ``(T, H, W)``
bool with True = operator pixel. ``SEGMENTERS`` / ``INPAINTERS`` are plugin registries
(entry-point groups ``kinedex_bench.segmenters`` / ``kinedex_bench.inpainters``).

    out, masks = preprocess_episode(frames_by_view, "skin", "temporal", ctx)
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .base import (
    ArrayContext,
    ContextError,
    Inpainter,
    MissingOperatorMaskError,
    MissingSimStateError,
    PreprocessContext,
    Segmenter,
    check_frames,
    check_masks,
)
from .inpainters import (
    INPAINTERS,
    NoneInpainter,
    ReplayInpainter,
    TeleaInpainter,
    TemporalInpainter,
    make_inpainter,
)
from .quality import aggregate_episodes, evaluate_episode, mask_iou, psnr, ssim, ssim_map
from .segmenters import SEGMENTERS, SKIN_RGB, OracleSegmenter, SkinSegmenter, make_segmenter

__all__ = [
    "INPAINTERS",
    "SEGMENTERS",
    "SKIN_RGB",
    "ArrayContext",
    "ContextError",
    "Inpainter",
    "MissingOperatorMaskError",
    "MissingSimStateError",
    "NoneInpainter",
    "OracleSegmenter",
    "PreprocessContext",
    "ReplayInpainter",
    "Segmenter",
    "SkinSegmenter",
    "TeleaInpainter",
    "TemporalInpainter",
    "aggregate_episodes",
    "check_frames",
    "check_masks",
    "evaluate_episode",
    "make_inpainter",
    "make_segmenter",
    "mask_iou",
    "preprocess_episode",
    "psnr",
    "ssim",
    "ssim_map",
]


def preprocess_episode(
    frames_by_view: Mapping[str, np.ndarray],
    segmenter: Segmenter | str,
    inpainter: Inpainter | str,
    ctx: PreprocessContext | None = None,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Segment then inpaint every view of one episode.

    ``segmenter`` / ``inpainter`` are instances or registered names (built with default parameters).
    ``ctx`` defaults to an empty :class:`ArrayContext` (enough for non-privileged methods).
    Returns ``(inpainted_by_view, masks_by_view)``: ``(T,H,W,3)`` uint8 and ``(T,H,W)`` bool per view.
    """
    seg = make_segmenter(segmenter) if isinstance(segmenter, str) else segmenter
    inp = make_inpainter(inpainter) if isinstance(inpainter, str) else inpainter
    if ctx is None:
        ctx = ArrayContext(views=tuple(frames_by_view))
    inpainted: dict[str, np.ndarray] = {}
    masks_by_view: dict[str, np.ndarray] = {}
    for view, frames in frames_by_view.items():
        check_frames(frames, f"frames[{view!r}]")
        masks = seg.segment(frames, ctx, view=view)
        masks_by_view[view] = masks
        inpainted[view] = inp.inpaint(frames, masks, ctx, view=view)
    return inpainted, masks_by_view
