"""Operator segmenters: ``segment(frames (T,H,W,3) uint8, ctx, view=) -> masks (T,H,W) bool``.

* ``oracle``: the simulator's segmentation of the operator's bodies (privileged), optionally dilated
  and with seeded boundary noise to model an imperfect segmenter.
* ``skin``: RGB only; a skin-colour model derived from the operator's skin albedo, an optional motion
  cue and morphological clean-up.

Third parties register more under the ``kinedex_bench.segmenters`` entry-point group (the value is
a class or factory taking keyword parameters and returning a :class:`~.base.Segmenter`).
"""

from __future__ import annotations

import colorsys
import zlib
from dataclasses import dataclass

import cv2
import numpy as np

from benchmark.registry import Registry

from .base import MissingOperatorMaskError, PreprocessContext, Segmenter, _resolve_view, check_masks

__all__ = ["SEGMENTERS", "OracleSegmenter", "SkinSegmenter", "make_segmenter"]

SEGMENTERS: Registry = Registry("segmenter", "kinedex_bench.segmenters")

# The simulated operator's skin albedo (MuJoCo geom RGBA, alpha dropped).
SKIN_RGB = (0.87, 0.68, 0.55)


def make_segmenter(name: str, **params) -> Segmenter:
    """Instantiate the registered segmenter ``name`` (unknown names list the valid ones)."""
    return SEGMENTERS.get(name)(**params)


def _disk(radius: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


def _dilate_stack(masks: np.ndarray, radius: int) -> np.ndarray:
    """Dilate (radius > 0) or erode (radius < 0) every frame of a (T,H,W) bool stack by a disk."""
    if radius == 0:
        return masks
    op = cv2.dilate if radius > 0 else cv2.erode
    k = _disk(abs(radius))
    u8 = np.ascontiguousarray(masks).view(np.uint8)
    return np.stack([op(m, k) for m in u8]).astype(bool)


def _view_rng(seed: int, view: str) -> np.random.Generator:
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, zlib.crc32(view.encode())])


# --------------------------------------------------------------------------- oracle


@SEGMENTERS.register("oracle")
@dataclass
class OracleSegmenter(Segmenter):
    """The simulator's operator segmentation (``ctx.operator_mask(view)``), made imperfect on request.

    ``boundary_noise_px``: each frame's boundary moves in or out by up to this many pixels, following a
    smooth random field with correlation length ``noise_scale_px`` (seeded by ``ctx.seed`` or
    ``seed`` and the view name). ``dilation_px`` then dilates (> 0) or erodes (< 0) by a disk.
    With both at 0 the oracle mask is returned exactly.
    """

    dilation_px: int = 0
    boundary_noise_px: float = 0.0
    noise_scale_px: float = 8.0
    seed: int | None = None  # overrides ctx.seed

    name = "oracle"
    privileged = True

    def _segment(self, frames: np.ndarray, ctx: PreprocessContext | None, view: str | None) -> np.ndarray:
        if ctx is None:
            raise MissingOperatorMaskError(
                "the oracle segmenter needs a context with the simulator's operator segmentation"
            )
        view = _resolve_view(ctx, view, "oracle segmenter")
        masks = np.asarray(ctx.operator_mask(view))
        if masks.dtype != np.bool_:
            masks = masks.astype(bool)
        check_masks(masks, frames, name=f"ctx.operator_mask({view!r})")
        masks = masks.copy()
        if self.boundary_noise_px > 0:
            seed = self.seed if self.seed is not None else getattr(ctx, "seed", 0)
            masks = self._perturb(masks, _view_rng(seed, view))
        return _dilate_stack(masks, int(self.dilation_px))

    def _perturb(self, masks: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        t, h, w = masks.shape
        gh = max(2, int(np.ceil(h / self.noise_scale_px)) + 1)
        gw = max(2, int(np.ceil(w / self.noise_scale_px)) + 1)
        out = np.empty_like(masks)
        amp = float(self.boundary_noise_px)
        for i in range(t):
            field = rng.uniform(-1.0, 1.0, size=(gh, gw)).astype(np.float32)
            field = cv2.resize(field, (w, h), interpolation=cv2.INTER_LINEAR)
            m = masks[i].view(np.uint8)
            # signed distance to the boundary: < 0 inside, > 0 outside, +-0.5 on the boundary pixels
            d_in = cv2.distanceTransform(m, cv2.DIST_L2, 3)
            d_out = cv2.distanceTransform(1 - m, cv2.DIST_L2, 3)
            sd = np.where(masks[i], 0.5 - d_in, d_out - 0.5)
            out[i] = sd < amp * field
        return out


# --------------------------------------------------------------------------- skin


def _hsv_of(rgb: tuple[float, float, float]) -> tuple[float, float, float]:
    h, s, v = colorsys.rgb_to_hsv(*rgb)
    return 360.0 * h, s, v


@SEGMENTERS.register("skin")
@dataclass
class SkinSegmenter(Segmenter):
    """Non-privileged skin-colour segmenter (RGB frames only).

    Colour model (dichromatic reflection under white lights, which is what MuJoCo's headlight and
    directional light give): a skin pixel is ``a * albedo + b * (1, 1, 1)``, with ``a`` the diffuse
    shading and ``b`` the specular highlight. Then

    * hue is invariant to both ``a`` and ``b`` -> a narrow window around the albedo hue (24.4 deg for
      the default albedo (0.87, 0.68, 0.55)). The half-width ``hue_tol_deg`` is set by 8-bit
      quantisation, not by the backgrounds: at the darkest accepted value (``val_min`` = 0.25) the
      skin's chroma max-min spans ~23 levels, so one level of error in a channel moves the hue by
      ~2.6 deg; 4 deg covers that with margin;
    * HSV saturation is invariant to ``a`` and only *decreases* with ``b`` -> it is at most the albedo
      saturation (0.368, plus ``sat_margin`` for quantisation) and at least ``sat_min_frac`` times it
      (bounded specular);
    * value must reach ``val_min``: darker pixels have unreliable hue.

    Accepted range with the defaults: hue 20.4-28.4 deg, saturation 0.26-0.44, value >= 0.25 (see
    :meth:`color_range`). Clipped highlights (hue drifts towards yellow) and shadowed pixels fall
    outside and are recovered by closing + hole filling. Grey/white/dark robot links (saturation ~ 0),
    saturated object colours, and grey-brown or wood tables (hue ~ 30 deg or saturation < 0.25) fall
    outside: on MuJoCo renders of a skin-coloured forearm+hand over seven table colours from
    (0.45, 0.4, 0.38) to (0.7, 0.6, 0.5) the colour test keeps ~93% of skin pixels with <= 0.1% false
    positives, mask IoU 0.76-0.78 at 96x128 (at 6 deg, wood tables at hue 30 deg were accepted).
    A table with the chroma of skin cannot be separated by colour alone; the optional ``motion`` cue
    (static cameras) keeps only pixels that differ from the episode's per-pixel temporal median.

    Clean-up per frame: open (``open_px``), close (``close_px``), fill holes, drop connected components
    smaller than ``min_area_frac`` of the frame, dilate by ``dilation_px``.
    """

    skin_rgb: tuple[float, float, float] = SKIN_RGB
    hue_tol_deg: float = 4.0
    sat_min_frac: float = 0.7
    sat_margin: float = 0.07
    val_min: float = 0.25
    motion: bool = False
    motion_thresh: int = 12
    open_px: int = 1
    close_px: int = 2
    fill_holes: bool = True
    min_area_frac: float = 0.002
    dilation_px: int = 2

    name = "skin"
    privileged = False

    def color_range(self) -> dict[str, tuple[float, float]]:
        """The accepted HSV box: hue in degrees, saturation and value in [0, 1]."""
        hue, sat, _ = _hsv_of(self.skin_rgb)
        return {
            "hue_deg": (hue - self.hue_tol_deg, hue + self.hue_tol_deg),
            "sat": (self.sat_min_frac * sat, min(1.0, sat + self.sat_margin)),
            "val": (self.val_min, 1.0),
        }

    def color_mask(self, frames: np.ndarray) -> np.ndarray:
        """Per-pixel colour test only, ``(T, H, W) bool``."""
        t, h, w, _ = frames.shape
        f = frames.reshape(t * h, w, 3).astype(np.float32) * np.float32(1.0 / 255.0)
        hsv = cv2.cvtColor(f, cv2.COLOR_RGB2HSV)  # float: H in [0, 360), S, V in [0, 1]
        hue, sat, val = hsv[..., 0], hsv[..., 1], hsv[..., 2]
        r = self.color_range()
        lo, hi = r["hue_deg"]
        dh = np.abs(((hue - 0.5 * (lo + hi)) + 180.0) % 360.0 - 180.0)  # circular hue distance
        ok = (dh <= 0.5 * (hi - lo)) & (sat >= r["sat"][0]) & (sat <= r["sat"][1]) & (val >= r["val"][0])
        return ok.reshape(t, h, w)

    def motion_mask(self, frames: np.ndarray) -> np.ndarray:
        """Pixels that differ from the per-pixel temporal median of the episode, ``(T, H, W) bool``."""
        med = np.median(frames, axis=0).astype(np.int16)
        diff = np.abs(frames.astype(np.int16) - med).max(axis=-1)
        return _dilate_stack(diff > self.motion_thresh, 2)

    def _segment(self, frames: np.ndarray, ctx: PreprocessContext | None, view: str | None) -> np.ndarray:
        masks = self.color_mask(frames)
        if self.motion and len(frames) > 2:
            masks &= self.motion_mask(frames)
        t, h, w = masks.shape
        min_area = self.min_area_frac * h * w
        k_open = _disk(self.open_px) if self.open_px > 0 else None
        k_close = _disk(self.close_px) if self.close_px > 0 else None
        out = np.zeros_like(masks)
        for i in range(t):
            m = masks[i].view(np.uint8).copy()
            if k_open is not None:
                m = cv2.morphologyEx(m, cv2.MORPH_OPEN, k_open)
            if k_close is not None:
                m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, k_close)
            if self.fill_holes:
                m = _fill_holes(m)
            if min_area > 0 and m.any():
                n, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
                keep = np.zeros(n, bool)
                keep[1:] = stats[1:, cv2.CC_STAT_AREA] >= min_area
                m = keep[lab].view(np.uint8)
            out[i] = m.astype(bool)
        return _dilate_stack(out, int(self.dilation_px))


def _fill_holes(m: np.ndarray) -> np.ndarray:
    """Fill background regions of a 0/1 uint8 mask that are not connected to the image border."""
    if not m.any():
        return m
    h, w = m.shape
    pad = np.zeros((h + 2, w + 2), np.uint8)
    pad[1:-1, 1:-1] = m
    flood = pad.copy()
    cv2.floodFill(flood, np.zeros((h + 4, w + 4), np.uint8), (0, 0), 1)
    holes = flood[1:-1, 1:-1] == 0
    return (m.astype(bool) | holes).view(np.uint8)
