"""Inpainters: ``inpaint(frames (T,H,W,3) uint8, masks (T,H,W) bool, ctx, view=) -> (T,H,W,3) uint8``.

Pixels outside the mask always come back bit-identical (enforced by :meth:`.base.Inpainter.inpaint`).

* ``none``: frames unchanged (the occluded baseline).
* ``telea``: OpenCV Telea fast-marching inpainting, frame by frame.
* ``temporal``: flow-guided propagation of background pixels from the other frames of the episode
  (ProPainter-style, no learning), Telea for what no frame shows.
* ``replay``: privileged; the frames re-rendered from the simulator state with the operator hidden.

Third parties (e.g. a GPU ProPainter) register more under the ``kinedex_bench.inpainters``
entry-point group: the value is a class or factory taking keyword parameters and returning an
:class:`~.base.Inpainter`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

from benchmark.registry import Registry

from .base import Inpainter, _missing_sim_state, _resolve_view

__all__ = [
    "INPAINTERS",
    "NoneInpainter",
    "ReplayInpainter",
    "TeleaInpainter",
    "TemporalInpainter",
    "make_inpainter",
    "push_pull_fill",
]

INPAINTERS: Registry = Registry("inpainter", "kinedex_bench.inpainters")


def make_inpainter(name: str, **params) -> Inpainter:
    """Instantiate the registered inpainter ``name`` (unknown names list the valid ones)."""
    return INPAINTERS.get(name)(**params)


def _telea_frames(frames: np.ndarray, masks: np.ndarray, radius: float, out: np.ndarray | None = None):
    out = frames.copy() if out is None else out
    for t in np.flatnonzero(masks.reshape(len(masks), -1).any(axis=1)):
        out[t] = cv2.inpaint(np.ascontiguousarray(out[t]), masks[t].view(np.uint8), radius, cv2.INPAINT_TELEA)
    return out


@INPAINTERS.register("none")
@dataclass
class NoneInpainter(Inpainter):
    """Returns the frames unchanged (operator still visible)."""

    name = "none"

    def _fill(self, frames, masks, ctx, view):
        return frames


@INPAINTERS.register("telea")
@dataclass
class TeleaInpainter(Inpainter):
    """``cv2.inpaint(..., cv2.INPAINT_TELEA)`` per frame with neighbourhood ``radius`` (pixels)."""

    radius: float = 3.0

    name = "telea"

    def _fill(self, frames, masks, ctx, view):
        return _telea_frames(frames, np.ascontiguousarray(masks), self.radius)


@INPAINTERS.register("replay")
@dataclass
class ReplayInpainter(Inpainter):
    """Privileged: masked pixels come from ``ctx.render_clean(view)`` (re-render, operator hidden).

    Needs the per-frame simulator state (``qpos``/``qvel``); raises :class:`MissingSimStateError`
    naming it when the context cannot render.
    """

    name = "replay"
    privileged = True

    def _fill(self, frames, masks, ctx, view):
        if ctx is None:
            raise _missing_sim_state(view or "?", "no context was given")
        view = _resolve_view(ctx, view, "replay inpainter")
        clean = ctx.render_clean(view)
        if clean is None:
            raise _missing_sim_state(view, f"{type(ctx).__name__}.render_clean returned None")
        clean = np.asarray(clean)
        if clean.shape != frames.shape or clean.dtype != np.uint8:
            raise ValueError(
                f"ctx.render_clean({view!r}): expected {tuple(frames.shape)} uint8, "
                f"got {tuple(clean.shape)} {clean.dtype}"
            )
        return clean


# --------------------------------------------------------------------------- temporal


def push_pull_fill(values: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Fill where ``weight == 0`` by pyramid push-pull (smooth membrane-like interpolation).

    ``values``: ``(H, W, C)`` float32; ``weight``: ``(H, W)`` float32 in [0, 1]. Pixels with weight 1
    keep their value exactly. Returns ``(H, W, C)`` float32 (zeros if nothing is known).
    """
    h, w, c = values.shape
    v = values * weight[..., None]
    ww = weight.astype(np.float32)
    pyr = [(v, ww)]
    while ww.min() <= 0 and (ww.shape[0] > 1 or ww.shape[1] > 1):
        nh, nw = max(1, (ww.shape[0] + 1) // 2), max(1, (ww.shape[1] + 1) // 2)
        v = cv2.resize(v, (nw, nh), interpolation=cv2.INTER_AREA).reshape(nh, nw, c)
        ww = cv2.resize(ww, (nw, nh), interpolation=cv2.INTER_AREA).reshape(nh, nw)
        pyr.append((v, ww))
    v, ww = pyr[-1]
    if ww.max() <= 0:
        return np.zeros_like(values)
    est = v / np.maximum(ww, 1e-12)[..., None]
    for v, ww in reversed(pyr[:-1]):
        lh, lw = ww.shape
        up = cv2.resize(est, (lw, lh), interpolation=cv2.INTER_LINEAR).reshape(lh, lw, c)
        a = np.clip(ww, 0.0, 1.0)[..., None]
        est = a * (v / np.maximum(ww, 1e-12)[..., None]) + (1.0 - a) * up
    return est.astype(np.float32)


@INPAINTERS.register("temporal")
@dataclass
class TemporalInpainter(Inpainter):
    """Flow-guided temporal propagation (ProPainter in spirit, classical and CPU-only).

    Uses only the RGB frames and the masks (never the context: that is what ``replay`` does).

    1. Optical flow between consecutive frames (OpenCV DIS "medium" preset, or Farneback: slower and,
       on flat-shaded renders, biased towards zero in weakly textured regions) on grey frames whose
       masked pixels were prefilled by push-pull. Inside the (dilated) masks of either frame, and
       where the forward-backward check fails (``fb_check_px``; None disables it), the flow is
       replaced by a push-pull completion of the surrounding flow.
    2. Camera motion: with ``camera_motion="auto"`` the episode is treated as a static camera when the
       median flow over unmasked pixels stays below ``static_thresh_px`` for every pair and its
       running sum (the camera's drift) below 1 px.
    3. Two temporal samples per masked pixel, one from the past and one from the future, each from a
       frame in which that point is unmasked. Static camera (the front view): the nearest unmasked
       observation of the same pixel before and after ``t`` (zero flow, no reach limit). Moving camera
       (the wrist view): chains of composed completed flows, forward and backward (up to
       ``max_reach`` frames each), stop at the first frame where the tracked point lies inside the
       image and is unmasked; the sample is read from that frame through the composed flow (one
       interpolation whatever the distance).
    4. Combination, decided from the frames alone (a shrinkage towards the spatial fill): where both
       samples exist and agree (every channel within ``agree_levels``) the point showed the same
       surface before and after; their mean is kept, blended with the Telea fill of the frame's whole
       mask at weight ``agree_telea_weight`` against 2 (0: their mean exactly). The other masked
       pixels are filled by Telea (``telea_radius``) around the agreed ones, and where samples exist
       the result is the weighted mean of the samples (weight 1 each) and that Telea value
       (``telea_weight``). On kinesthetic demonstrations what lies behind the operator is mostly the
       robot, which moves with the operator's arm, so even agreeing samples can show the background
       where the robot now is, and a lone or disagreeing sample is often the wrong surface: blending
       independent guesses with the smooth spatial fill lowers the squared error. Pixels no frame
       shows are filled last, by Telea around everything filled so far. The weights were chosen on
       three kinesthetic episodes (bottle, cup, peg; seed 0) and checked on others (seed 100).
    """

    flow: Literal["dis", "farneback"] = "dis"
    camera_motion: Literal["auto", "static", "moving"] = "auto"
    static_thresh_px: float = 0.25
    max_reach: int = 30
    flow_mask_dilate_px: int = 3
    fb_check_px: float | None = 0.5
    telea_radius: float = 3.0
    telea_weight: float = 3.0
    agree_levels: float | None = 8.0
    agree_telea_weight: float = 1.0

    name = "temporal"

    # ---- flow

    def _flow_fn(self):
        if self.flow == "dis":
            dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
            return lambda a, b: dis.calc(a, b, None)
        if self.flow == "farneback":
            return lambda a, b: cv2.calcOpticalFlowFarneback(a, b, None, 0.5, 3, 11, 3, 5, 1.1, 0)
        raise ValueError(f"temporal inpainter: unknown flow {self.flow!r}; valid: 'dis', 'farneback'")

    def _flows(self, frames: np.ndarray, masks: np.ndarray):
        """Completed flows ``fwd[t]: t -> t+1`` and ``bwd[t]: t+1 -> t``, each ``(T-1, H, W, 2)``, and
        the per-pair median forward flow over unmasked pixels, ``(T-1, 2)``."""
        t_n, h, w = masks.shape
        gray = np.empty((t_n, h, w), np.uint8)
        for t in range(t_n):
            g = cv2.cvtColor(frames[t], cv2.COLOR_RGB2GRAY)
            if masks[t].any():
                known = (~masks[t]).astype(np.float32)
                g = push_pull_fill(g[..., None].astype(np.float32), known)[..., 0]
                g = np.clip(g + 0.5, 0, 255).astype(np.uint8)
            gray[t] = g
        k = cv2.getStructuringElement(
            cv2.MORPH_ELLIPSE, (2 * self.flow_mask_dilate_px + 1, 2 * self.flow_mask_dilate_px + 1)
        )
        calc = self._flow_fn()
        fwd = np.empty((max(t_n - 1, 0), h, w, 2), np.float32)
        bwd = np.empty_like(fwd)
        gx, gy = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
        medians = []
        for t in range(t_n - 1):
            f = calc(gray[t], gray[t + 1])
            b = calc(gray[t + 1], gray[t])
            bad = (masks[t] | masks[t + 1]).view(np.uint8)
            bad = cv2.dilate(bad, k) if bad.any() else bad
            good_f = good_b = bad == 0
            if self.fb_check_px is not None:
                good_f = good_f & self._consistent(f, b, gx, gy)
                good_b = good_b & self._consistent(b, f, gx, gy)
            medians.append(np.median(f[good_f], axis=0) if good_f.any() else np.zeros(2))
            fwd[t] = push_pull_fill(f, good_f.astype(np.float32)) if not good_f.all() else f
            bwd[t] = push_pull_fill(b, good_b.astype(np.float32)) if not good_b.all() else b
        return fwd, bwd, np.asarray(medians, np.float64).reshape(-1, 2)

    def _consistent(self, f, b, gx, gy) -> np.ndarray:
        """Forward-backward check: ``|f(x) + b(x + f(x))|`` within ``fb_check_px`` (+5% of |f|)."""
        b_at = cv2.remap(b, gx + f[..., 0], gy + f[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        err = np.hypot(f[..., 0] + b_at[..., 0], f[..., 1] + b_at[..., 1])
        return err <= self.fb_check_px + 0.05 * np.hypot(f[..., 0], f[..., 1])

    def _looks_static(self, medians: np.ndarray) -> bool:
        """Static camera: every pair's median flow is small and it never drifts by a pixel."""
        if len(medians) == 0:
            return True
        step = np.hypot(medians[:, 0], medians[:, 1])
        drift = np.hypot(*np.cumsum(medians, axis=0).T)
        self.last_median_flow_px_ = float(step.max())
        return bool(step.max() < self.static_thresh_px and drift.max() < 1.0)

    # ---- filling

    def _fill(self, frames, masks, ctx, view):
        masks = np.ascontiguousarray(masks)
        if self.camera_motion not in ("auto", "static", "moving"):
            raise ValueError(
                f"camera_motion: expected 'auto', 'static' or 'moving', got {self.camera_motion!r}"
            )
        if not masks.any():
            return frames.copy()
        t_n = len(frames)
        static = self.camera_motion == "static"
        samples = None
        if t_n > 1 and not static:
            fwd, bwd, medians = self._flows(frames, masks)
            if self.camera_motion == "auto":
                static = self._looks_static(medians)
            if not static:
                samples = self._samples_flow(frames, masks, fwd, bwd)
        if t_n > 1 and static:
            samples = _samples_static(frames, masks)
        self.last_camera_motion_ = "static" if static else "moving"  # diagnostics
        if samples is None:
            return _telea_frames(frames, masks, self.telea_radius)
        return self._combine(frames, masks, *samples)

    def _samples_flow(self, frames, masks, fwd, bwd):
        """Per masked pixel (in ``np.nonzero(masks)`` order): the first valid sample along the backward
        and the forward flow chain, ``(before (N,3), has_before (N,), after, has_after)``."""
        t_n = len(frames)
        rgbm = np.concatenate([frames, (masks[..., None].astype(np.uint8) * 255)], axis=-1)
        border = (0, 0, 0, 255)  # outside the image counts as masked
        n_all = int(masks.sum())
        vals = {sgn: np.zeros((n_all, 3), np.uint8) for sgn in (-1, +1)}
        got = {sgn: np.zeros(n_all, bool) for sgn in (-1, +1)}
        start = 0
        for t in range(t_n):
            ys, xs = np.nonzero(masks[t])
            if ys.size == 0:
                continue
            sl = slice(start, start + ys.size)
            start += ys.size
            px, py = xs.astype(np.float32), ys.astype(np.float32)
            for sgn in (-1, +1):
                v, g = vals[sgn][sl], got[sgn][sl]
                idx = np.arange(ys.size)
                acc = np.zeros((ys.size, 2), np.float32)  # composed flow t -> t + sgn * d
                for d in range(1, self.max_reach + 1):
                    s = t + sgn * d
                    if not (0 <= s < t_n) or idx.size == 0:
                        break
                    f = fwd[s - 1] if sgn > 0 else bwd[s]  # flow (s - sgn) -> s
                    acc += _sample(f, px[idx] + acc[:, 0], py[idx] + acc[:, 1], cv2.BORDER_REPLICATE)
                    samp = _sample(rgbm[s], px[idx] + acc[:, 0], py[idx] + acc[:, 1], cv2.BORDER_CONSTANT, border)
                    take = samp[:, 3] == 0
                    v[idx[take]] = samp[take, :3]
                    g[idx[take]] = True
                    idx, acc = idx[~take], acc[~take]
        return vals[-1], got[-1], vals[+1], got[+1]

    def _combine(self, frames, masks, before, has_b, after, has_a):
        """Agreeing sample pairs first, then the others blended with Telea, then Telea for the rest."""
        out = frames.copy()
        tt, yy, xx = np.nonzero(masks)
        before, after = before.astype(np.float32), after.astype(np.float32)
        wb, wa = has_b.astype(np.float32), has_a.astype(np.float32)
        n = wb + wa
        mean = (wb[:, None] * before + wa[:, None] * after) / np.maximum(n, 1.0)[:, None]
        agree = has_b & has_a
        if self.agree_levels is not None:
            agree &= np.abs(before - after).max(axis=1) <= self.agree_levels
        else:
            agree[:] = False
        out[tt[agree], yy[agree], xx[agree]] = _to_uint8(mean[agree])
        some = (n > 0) & ~agree
        if some.any():
            if self.telea_weight > 0:
                rest = np.zeros_like(masks)
                rest[tt[~agree], yy[~agree], xx[~agree]] = True
                tel = _telea_frames(out, rest, self.telea_radius)[tt[some], yy[some], xx[some]]
                w = np.float32(self.telea_weight)
                val = (n[some, None] * mean[some] + w * tel.astype(np.float32)) / (n[some] + w)[:, None]
            else:
                val = mean[some]
            out[tt[some], yy[some], xx[some]] = _to_uint8(val)
        none = n == 0
        if none.any():
            hole = np.zeros_like(masks)
            hole[tt[none], yy[none], xx[none]] = True
            _telea_frames(out, hole, self.telea_radius, out=out)
        if self.agree_telea_weight > 0 and agree.any():
            # agreeing pairs are blended too, with the Telea fill of the whole mask (no propagated context)
            ta = _telea_frames(frames, masks, self.telea_radius)[tt[agree], yy[agree], xx[agree]].astype(np.float32)
            w = np.float32(self.agree_telea_weight)
            out[tt[agree], yy[agree], xx[agree]] = _to_uint8((2 * mean[agree] + w * ta) / (2 + w))
        return out


def _to_uint8(x: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(x), 0, 255).astype(np.uint8)


def _samples_static(frames: np.ndarray, masks: np.ndarray):
    """Per masked pixel (in ``np.nonzero(masks)`` order): the nearest unmasked observation of the same
    pixel before and after, ``(before (N,3), has_before (N,), after, has_after)``."""
    t_n, h, w = masks.shape
    prev = np.empty((t_n, h, w), np.int32)
    nxt = np.empty((t_n, h, w), np.int32)
    last = np.full((h, w), -1, np.int32)
    for t in range(t_n):
        last = np.where(masks[t], last, t)
        prev[t] = last
    last = np.full((h, w), -1, np.int32)
    for t in range(t_n - 1, -1, -1):
        last = np.where(masks[t], last, t)
        nxt[t] = last
    tt, yy, xx = np.nonzero(masks)
    p, n = prev[tt, yy, xx], nxt[tt, yy, xx]
    return frames[np.maximum(p, 0), yy, xx], p >= 0, frames[np.maximum(n, 0), yy, xx], n >= 0


_CHUNK = 1024  # remap's maps must stay below 32767 per side: sample point lists as (n/1024, 1024)


def _sample(img: np.ndarray, x: np.ndarray, y: np.ndarray, border: int, value=0) -> np.ndarray:
    """Bilinear samples of ``img`` (H,W[,C]) at the points ``(x, y)`` (N,): returns (N, C)."""
    n = x.size
    rows = max(1, -(-n // _CHUNK))
    cols = _CHUNK if n > _CHUNK else max(n, 1)
    mx = np.zeros(rows * cols, np.float32)
    my = np.zeros(rows * cols, np.float32)
    mx[:n], my[:n] = x, y
    res = cv2.remap(img, mx.reshape(rows, cols), my.reshape(rows, cols), cv2.INTER_LINEAR,
                    borderMode=border, borderValue=value)
    return res.reshape(rows * cols, -1)[:n]
