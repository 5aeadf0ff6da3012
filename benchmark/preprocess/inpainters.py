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

    1. Optical flow between consecutive frames (OpenCV DIS "medium" preset, or Farneback: slower and,
       on flat-shaded renders, biased towards zero in weakly textured regions) on grey frames whose
       masked pixels were prefilled by push-pull. Inside the (dilated) masks of either frame, and
       where the forward-backward check fails (``fb_check_px``; None disables it), the flow is
       replaced by a push-pull completion of the surrounding flow.
    2. Camera motion: with ``camera_motion="auto"`` the episode is treated as a static camera when the
       median flow over unmasked pixels stays below ``static_thresh_px`` for every pair and its
       running sum (the camera's drift) below 1 px. A static camera (the front view) estimates each
       masked pixel as a weighted mean of its nearest unmasked observation before ``t`` and after ``t``
       (zero flow, no reach limit; weight 1 each) and the Telea fill of frame ``t`` (weight
       ``static_telea_weight``). On the kinesthetic renders what lies behind the operator is mostly the
       robot, which moves with the operator's arm, so a single past or future observation is often the
       wrong surface: the mean of two independent guesses and the smooth spatial fill has a lower
       squared error than either. Where the two observations agree (every channel within
       ``static_agree_levels``) the pixel showed the same surface before and after, i.e. static
       background, and their mean is taken without Telea (``None``: always blend).
    3. Moving camera: for each frame, chains of composed flows go forward and backward (d = 1, 2, ...,
       ``max_reach``), alternating; each masked pixel takes the first neighbour sample that lies inside
       the image and is not masked in that neighbour. A sample is taken from the original neighbour
       frame through the composed flow, so there is one interpolation whatever the distance.
    4. Pixels that no frame shows fall back to Telea (``telea_radius``) around the propagated ones.
    """

    flow: Literal["dis", "farneback"] = "dis"
    camera_motion: Literal["auto", "static", "moving"] = "auto"
    static_thresh_px: float = 0.25
    max_reach: int = 30
    flow_mask_dilate_px: int = 3
    fb_check_px: float | None = 0.5
    telea_radius: float = 3.0
    static_telea_weight: float = 2.0
    static_agree_levels: float | None = 8.0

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

    # ---- propagation

    def _fill(self, frames, masks, ctx, view):
        masks = np.ascontiguousarray(masks)
        out = frames.copy()
        if not masks.any():
            return out
        holes = masks.copy()
        if self.camera_motion not in ("auto", "static", "moving"):
            raise ValueError(
                f"camera_motion: expected 'auto', 'static' or 'moving', got {self.camera_motion!r}"
            )
        static = self.camera_motion == "static"
        if len(frames) > 1 and not static:
            fwd, bwd, medians = self._flows(frames, masks)
            if self.camera_motion == "auto":
                static = self._looks_static(medians)
            if not static:
                self._propagate_flow(frames, masks, fwd, bwd, out, holes)
        if len(frames) > 1 and static:
            self._propagate_static(frames, masks, out, holes, self.static_telea_weight, self.telea_radius,
                                   self.static_agree_levels)
        self.last_camera_motion_ = "static" if static else "moving"  # diagnostics
        if holes.any():
            _telea_frames(out, holes, self.telea_radius, out=out)
        return out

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

    @staticmethod
    def _propagate_static(frames, masks, out, holes, telea_weight: float = 2.0, telea_radius: float = 3.0,
                          agree_levels: float | None = 8.0):
        """Static camera: weighted mean of the nearest unmasked observation before and after each masked
        pixel (weight 1 each, where they exist) and the Telea fill of its frame (``telea_weight``, 0
        where the two observations agree within ``agree_levels``)."""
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
        has_p, has_n = p >= 0, n >= 0
        wp, wn = has_p.astype(np.float32), has_n.astype(np.float32)
        before = frames[np.maximum(p, 0), yy, xx].astype(np.float32)
        after = frames[np.maximum(n, 0), yy, xx].astype(np.float32)
        num = wp[:, None] * before + wn[:, None] * after
        den = wp + wn
        if telea_weight > 0:
            wt = np.full(tt.size, telea_weight, np.float32)
            if agree_levels is not None:
                agree = has_p & has_n & (np.abs(before - after).max(axis=1) <= agree_levels)
                wt[agree] = 0.0
            tel = _telea_frames(frames, masks, telea_radius)[tt, yy, xx]
            num += wt[:, None] * tel
            den += wt
        ok = den > 0
        tt, yy, xx = tt[ok], yy[ok], xx[ok]
        out[tt, yy, xx] = np.clip(np.rint(num[ok] / den[ok, None]), 0, 255).astype(np.uint8)
        holes[tt, yy, xx] = False

    def _propagate_flow(self, frames, masks, fwd, bwd, out, holes):
        t_n = len(frames)
        rgbm = np.concatenate([frames, (masks[..., None].astype(np.uint8) * 255)], axis=-1)
        border = (0, 0, 0, 255)  # outside the image counts as masked
        for t in range(t_n):
            ys, xs = np.nonzero(holes[t])
            if ys.size == 0:
                continue
            px, py = xs.astype(np.float32), ys.astype(np.float32)
            # accumulated (composed) flow from frame t to frame t + sgn * d, per remaining pixel
            acc = {+1: np.zeros((ys.size, 2), np.float32), -1: np.zeros((ys.size, 2), np.float32)}
            alive = {+1: True, -1: True}
            for d in range(1, self.max_reach + 1):
                for sgn in (+1, -1):
                    s = t + sgn * d
                    if not alive[sgn] or not (0 <= s < t_n):
                        alive[sgn] = False
                        continue
                    f = fwd[s - 1] if sgn > 0 else bwd[s]  # flow (s - sgn) -> s
                    a = acc[sgn]
                    a += _sample(f, px + a[:, 0], py + a[:, 1], cv2.BORDER_REPLICATE)
                    samp = _sample(rgbm[s], px + a[:, 0], py + a[:, 1], cv2.BORDER_CONSTANT, border)
                    take = samp[:, 3] == 0
                    if take.any():
                        out[t, ys[take], xs[take]] = samp[take, :3]
                        keep = ~take
                        ys, xs, px, py = ys[keep], xs[keep], px[keep], py[keep]
                        acc = {k: v[keep] for k, v in acc.items()}
                if ys.size == 0 or not (alive[+1] or alive[-1]):
                    break
            holes[t] = False
            holes[t, ys, xs] = True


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
