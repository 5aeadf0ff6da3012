"""Short mp4 clips of an episode for the report: the front view with the tactile heat map beside it.

A clip is a function of arrays alone, so a collection attempt (from its episode store) and a policy
rollout (from its recorded observations) give the same picture::

    +------------------+ +--+
    |                  | |  |  thumb     each pad: the normal channel of its 10 x 12 taxels,
    |    front view    | |  |  index     black (0 N) -> red -> yellow (>= TAXEL_FULL_SCALE_N),
    |    (x scale)     | |  |  middle    one fixed physical scale for every clip
    |                  | |  |  ring
    +------------------+ |  |  little
                         +--+

Encoded with PyAV (libx264, yuv420p), ~20 kB for an 8 s clip at 48 x 64 (x 3): small enough to embed
dozens in a self-contained html report.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

#: taxel normal force shown at full brightness (N); a 2 N fingertip grip spread over ~10 taxels
TAXEL_FULL_SCALE_N = 0.5
PAD_GRID = (10, 12)


def heat(x: np.ndarray, full: float = TAXEL_FULL_SCALE_N) -> np.ndarray:
    """Map forces (any shape) to RGB uint8, black -> red -> yellow -> white at ``full`` and above."""
    v = np.clip(np.asarray(x, dtype=np.float32) / full, 0.0, 1.0)
    r = np.clip(3 * v, 0, 1)
    g = np.clip(3 * v - 1, 0, 1)
    b = np.clip(3 * v - 2, 0, 1)
    return (np.stack([r, g, b], -1) * 255).astype(np.uint8)


def compose(front: np.ndarray, tactile: np.ndarray | None, scale: int = 3) -> np.ndarray:
    """Frames (T, H', W', 3) uint8: ``front`` (T, H, W, 3) enlarged ``scale`` times, and beside it the
    five pads' normal forces from ``tactile`` (T, 5, 120, 3) stacked top (thumb) to bottom."""
    f = np.repeat(np.repeat(front, scale, axis=1), scale, axis=2)
    T, H, W, _ = f.shape
    if tactile is None:
        canvas = f
    else:
        rows, cols = PAD_GRID
        pads = heat(tactile[..., 0].reshape(T, 5, rows, cols))            # (T, 5, 10, 12, 3)
        k = max(2, (H - 4 * 2) // (5 * rows))                             # pads fill the height
        pads = np.repeat(np.repeat(pads, k, axis=2), k, axis=3)
        ph, pw = rows * k, cols * k
        side = np.full((T, max(H, 5 * ph + 8), pw + 4, 3), 70, np.uint8)   # grey frame around the pads
        for i in range(5):
            y = i * (ph + 2)
            side[:, y:y + ph, 2:2 + pw] = pads[:, i]
        canvas = np.zeros((T, max(H, side.shape[1]), W + side.shape[2], 3), np.uint8)
        canvas[:, :H, :W] = f
        canvas[:, :side.shape[1], W:] = side
    h, w = canvas.shape[1] + canvas.shape[1] % 2, canvas.shape[2] + canvas.shape[2] % 2   # yuv420p: even sizes
    if (h, w) != canvas.shape[1:3]:
        canvas = np.pad(canvas, ((0, 0), (0, h - canvas.shape[1]), (0, w - canvas.shape[2]), (0, 0)))
    return canvas


def encode_mp4(frames: np.ndarray, fps: int = 10, crf: int = 23) -> bytes:
    """H.264 mp4 of ``frames`` (T, H, W, 3) uint8 with even H and W."""
    import av

    buf = io.BytesIO()
    with av.open(buf, mode="w", format="mp4") as c:
        s = c.add_stream("libx264", rate=fps)
        s.width, s.height = int(frames.shape[2]), int(frames.shape[1])
        s.pix_fmt = "yuv420p"
        s.options = {"crf": str(crf), "movflags": "+faststart"}
        for i, img in enumerate(frames):
            fr = av.VideoFrame.from_ndarray(np.ascontiguousarray(img), format="rgb24")
            fr.pts = i
            for p in s.encode(fr):
                c.mux(p)
        for p in s.encode():
            c.mux(p)
    return buf.getvalue()


def write_clip(path: str | Path, front: np.ndarray, tactile: np.ndarray | None = None, fps: int = 10,
               max_frames: int = 300, scale: int = 3) -> Path:
    """Write the clip of one episode to ``path`` (atomically); long episodes keep every k-th frame
    so that at most ``max_frames`` remain (the clip then plays faster than real time)."""
    step = max(1, -(-len(front) // max_frames))
    frames = compose(front[::step], None if tactile is None else tactile[::step], scale)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(encode_mp4(frames, fps))
    tmp.replace(path)
    return path
