"""Offscreen rendering of the ``front`` and ``wrist`` cameras, tuned for CPU (no shadows, no
multisampling), plus segmentation rendering for masks.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

CAMERAS = ("front", "wrist")

GL_HELP = (
    "could not create an OpenGL context for offscreen rendering (MUJOCO_GL={gl}). "
    "Headless rendering needs EGL/Mesa: on Debian/Ubuntu `apt-get install libegl1 libgl1 libgles2 "
    "libgl1-mesa-dri`; or set MUJOCO_GL=osmesa with libosmesa6 installed. "
    "To run without images pass render=False. Original error: {err}"
)


class RenderError(RuntimeError):
    pass


def _backend() -> str:
    try:
        from mujoco.rendering.classic import gl_context

        return gl_context.GLContext.__module__
    except Exception:  # noqa: BLE001
        return "unknown"


#: MuJoCo's default tessellation of cylinders, capsules, spheres and ellipsoids (``vis.quality``)
DEFAULT_SLICES, DEFAULT_STACKS = 28, 16


def tessellation(height: int, width: int) -> tuple[int, int]:
    """Slices and stacks for drawing round primitives at this image size: the fewest slices whose
    polygon stays within one pixel of the circle it stands for, for a primitive as wide as the
    image's short side (radius r = min(H, W) / 2 px; an n-gon's sagitta is r (1 - cos(pi / n)),
    so n = ceil(pi / acos(1 - 1 / r))), at most MuJoCo's default. On CPU rendering the
    triangles, not the pixels, set the cost: at 48x64 this draws 11 slices instead of 28;
    ``make perf`` (``render``) measures the speed-up and the pixel change against the default."""
    r = min(int(height), int(width)) / 2.0
    n = DEFAULT_SLICES if r <= 1 else int(np.ceil(np.pi / np.arccos(1.0 - 1.0 / r)))
    n = int(np.clip(n, 8, DEFAULT_SLICES))
    return n, max(4, int(np.ceil(n * DEFAULT_STACKS / DEFAULT_SLICES)))


class Cameras:
    """Renders named cameras at one resolution. ``rgb(data) -> {cam: (H, W, 3) uint8}``;
    ``segmentation(data) -> {cam: (H, W) int32 geom id or -1}``."""

    def __init__(self, model: mujoco.MjModel, height: int = 96, width: int = 128,
                 cameras: tuple[str, ...] = CAMERAS, slices: tuple[int, int] | None = None):
        """``slices``: (slices, stacks) of round primitives (default :func:`tessellation`)."""
        model.vis.quality.offsamples = 0
        model.vis.quality.numslices, model.vis.quality.numstacks = slices or tessellation(height, width)
        try:
            self.renderer = mujoco.Renderer(model, height, width)
        except Exception as exc:  # noqa: BLE001 - any GL failure gets the same guidance
            msg = GL_HELP.format(gl=os.environ.get("MUJOCO_GL", "(unset)"), err=exc)
            backend = _backend()
            if "glfw" in backend and not os.environ.get("DISPLAY"):
                msg = (f"mujoco chose the {backend} backend, which needs a display: mujoco was imported "
                       "before MUJOCO_GL was set. Export MUJOCO_GL=egl in the shell, or import benchmark "
                       "before mujoco. " + msg)
            raise RenderError(msg) from exc
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self.cameras = tuple(cameras)
        self.cam_ids = {c: model.camera(c).id for c in cameras}
        self.option = mujoco.MjvOption()
        self.height, self.width = height, width

    def rgb(self, data: mujoco.MjData, option: mujoco.MjvOption | None = None) -> dict[str, np.ndarray]:
        out = {}
        for c in self.cameras:
            self.renderer.update_scene(data, camera=self.cam_ids[c], scene_option=option or self.option)
            out[c] = self.renderer.render().copy()
        return out

    def segmentation(self, data: mujoco.MjData, option: mujoco.MjvOption | None = None) -> dict[str, np.ndarray]:
        self.renderer.enable_segmentation_rendering()
        try:
            out = {}
            for c in self.cameras:
                self.renderer.update_scene(data, camera=self.cam_ids[c], scene_option=option or self.option)
                seg = self.renderer.render()
                out[c] = np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1).astype(np.int32)
            return out
        finally:
            self.renderer.disable_segmentation_rendering()

    def close(self) -> None:
        self.renderer.close()
