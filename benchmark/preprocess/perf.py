"""Inpainter throughput on one core: ``python -m benchmark.preprocess.perf``.

``perf_inpainters()`` times every registered inpainter on a synthetic 60-frame 96x128 episode in
which an arm-like capsule (~15% of the frame) sweeps over a textured background; ``camera="moving"``
pans the background by a few pixels per frame (a wrist camera, the slower path of ``temporal``),
``camera="static"`` keeps it still (the front camera). ``replay`` is timed with an
:class:`~.base.ArrayContext` holding the clean frames (it then only measures the compositing).
Targets: telea >= 100 frames/s, temporal >= 25 frames/s (``perf_report`` checks both camera paths).
"""

from __future__ import annotations

import json
import logging
import time

import cv2
import numpy as np

from .base import ArrayContext
from .inpainters import INPAINTERS

__all__ = ["perf_inpainters", "perf_report", "synthetic_occluded_episode"]

log = logging.getLogger(__name__)

TARGET_FPS = {"telea": 100.0, "temporal": 25.0}


def synthetic_occluded_episode(
    n_frames: int = 60, height: int = 96, width: int = 128, camera: str = "moving", seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(frames, masks, clean)``: ``(T,H,W,3)`` uint8, ``(T,H,W)`` bool, ``(T,H,W,3)`` uint8."""
    rng = np.random.default_rng(seed)
    step = (2.0, 1.0) if camera == "moving" else (0.0, 0.0)
    pad_x, pad_y = int(abs(step[0]) * n_frames) + 2, int(abs(step[1]) * n_frames) + 2
    big_h, big_w = height + pad_y, width + pad_x
    noise = rng.uniform(0, 255, size=(big_h // 4 + 1, big_w // 4 + 1, 3)).astype(np.float32)
    bg = cv2.resize(noise, (big_w, big_h), interpolation=cv2.INTER_CUBIC)
    bg += rng.normal(0, 12, size=bg.shape).astype(np.float32)
    for _ in range(12):
        x, y = int(rng.integers(0, big_w - 12)), int(rng.integers(0, big_h - 12))
        cv2.rectangle(bg, (x, y), (x + int(rng.integers(6, 20)), y + int(rng.integers(6, 20))),
                      tuple(float(c) for c in rng.uniform(0, 255, 3)), -1)
    bg = np.clip(bg, 0, 255).astype(np.uint8)
    clean = np.empty((n_frames, height, width, 3), np.uint8)
    masks = np.zeros((n_frames, height, width), bool)
    for t in range(n_frames):
        ox, oy = int(round(step[0] * t)), int(round(step[1] * t))
        clean[t] = bg[oy:oy + height, ox:ox + width]
        # arm: capsule from below the bottom-right corner to a hand point sweeping left and back
        phase = t / max(n_frames - 1, 1)
        hx = int(width * (0.75 - 0.5 * np.sin(np.pi * phase)))
        hy = int(height * (0.35 + 0.1 * np.cos(2 * np.pi * phase)))
        m = np.zeros((height, width), np.uint8)
        cv2.line(m, (width + 10, height + 10), (hx, hy), 1, thickness=int(0.19 * height))
        masks[t] = m.astype(bool)
    frames = clean.copy()
    frames[masks] = (222, 173, 140)
    return frames, masks, clean


def perf_inpainters(
    n_frames: int = 60,
    height: int = 96,
    width: int = 128,
    camera: str = "moving",
    repeats: int = 3,
    names: list[str] | None = None,
    clock: str = "cpu",
) -> dict[str, float]:
    """Frames per second of each registered inpainter (median of ``repeats`` runs), OpenCV on one thread.

    ``clock="cpu"`` divides by the process CPU time (one core's work, robust to other load on a
    shared machine); ``clock="wall"`` by elapsed time. An inpainter that cannot be built with default
    parameters or fails on the synthetic episode is reported as ``nan``.
    """
    timer = {"cpu": time.process_time, "wall": time.perf_counter}[clock]
    frames, masks, clean = synthetic_occluded_episode(n_frames, height, width, camera)
    ctx = ArrayContext(operator_masks={"cam": masks}, clean_frames={"cam": clean}, views=("cam",))
    prev_threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        fps: dict[str, float] = {}
        for name in names or INPAINTERS.names():
            times = []
            try:
                inp = INPAINTERS.get(name)()
                for _ in range(max(1, repeats)):
                    t0 = timer()
                    inp.inpaint(frames, masks, ctx, view="cam")
                    times.append(timer() - t0)
            except Exception as exc:  # a broken plugin must not hide the others' numbers
                log.warning("perf: inpainter %r failed: %s", name, exc)
                fps[name] = float("nan")
                continue
            fps[name] = n_frames / max(float(np.median(times)), 1e-9)
        return fps
    finally:
        cv2.setNumThreads(prev_threads)


def perf_report(height: int = 96, width: int = 128, repeats: int = 3) -> dict:
    """Both camera paths, the targets and whether each is met (the moving camera is the slower path)."""
    res: dict = {cam: perf_inpainters(height=height, width=width, camera=cam, repeats=repeats)
                 for cam in ("moving", "static")}
    res["wall_moving"] = perf_inpainters(height=height, width=width, camera="moving", clock="wall", repeats=repeats)
    res["masked_fraction"] = float(synthetic_occluded_episode(height=height, width=width)[1].mean())
    res["targets_fps"] = dict(TARGET_FPS)
    res["targets_met"] = {n: bool(min(res[c][n] for c in ("moving", "static")) >= f) for n, f in TARGET_FPS.items()}
    res["size"] = f"{height}x{width}"
    return res


def main() -> None:
    print(json.dumps(perf_report(), indent=2))


if __name__ == "__main__":
    main()
