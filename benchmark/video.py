"""mp4 writing with OpenCV (mp4v codec), with an optional caption bar."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np


class VideoWriter:
    def __init__(self, path: str | Path, fps: int = 10):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = fps
        self._w = None

    def write(self, rgb: np.ndarray, caption: str | None = None) -> None:
        frame = np.ascontiguousarray(rgb[:, :, ::-1])
        if caption:
            cv2.putText(frame, caption, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
        if self._w is None:
            h, w = frame.shape[:2]
            self._w = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
            if not self._w.isOpened():
                raise RuntimeError(f"could not open a video writer for {self.path}")
        self._w.write(frame)

    def close(self) -> None:
        if self._w is not None:
            self._w.release()
            self._w = None


class FrameRecorder:
    """Wraps an env and keeps a front-view frame after every reset/step (for videos)."""

    def __init__(self, env, height: int = 240, width: int = 320, camera: str = "front"):
        from benchmark.sim.cameras import Cameras

        self.env = env
        self.camera = camera
        self.cams = Cameras(env.world.model, height, width, (camera,))
        self.frames: list[np.ndarray] = []

    def _grab(self) -> None:
        self.frames.append(self.cams.rgb(self.env.world.data)[self.camera])

    def reset(self, **kw):
        out = self.env.reset(**kw)
        self.frames = []
        self._grab()
        return out

    def step(self, action):
        out = self.env.step(action)
        self._grab()
        return out

    def save(self, path, caption: str | None = None, fps: int = 10) -> None:
        w = VideoWriter(path, fps=fps)
        for f in self.frames:
            w.write(f, caption=caption)
        w.close()

    def __getattr__(self, name):
        return getattr(self.env, name)
