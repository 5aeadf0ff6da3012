"""Re-rendering recorded episodes from their stored simulator states.

:class:`EpisodeRenderer` (``episode_renderer(meta, episode)``) rebuilds the collection env from
the metadata (the collector's operator bodies included) and renders any frame with the operator
visible or hidden (geom group 5 off). :class:`SimReplayContext` wraps it in the preprocessing
context protocol (:class:`benchmark.preprocess.base.PreprocessContext`): ``views``, ``seed``,
``operator_mask(view) -> (T, H, W) bool`` and ``render_clean(view) -> (T, H, W, 3) uint8``.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np

from benchmark.dataset import Episode
from benchmark.preprocess.base import MissingOperatorMaskError, MissingSimStateError, PreprocessContext

from .operator.body import operator_geom_ids
from .recording import VIEWS, VISUAL_FIELDS, model_fingerprint, refresh_kinematics, render_option


class EpisodeRenderer:
    """Re-renders an episode's frames from its stored simulator states."""

    def __init__(self, meta: dict, data: dict, env=None):
        from .base import make_collection_env
        from .registry import make_collector

        missing = [k for k in ("qpos", "qvel") if k not in data]
        if missing:
            raise MissingSimStateError(f"episode has no per-frame simulator state {missing}: cannot re-render "
                                       "(record it with the collectors of this package)")
        self.meta, self.data = meta, data
        extra = meta.get("extra") or {}
        img = extra.get("image") or {}
        h = int(img.get("height", data["front_rgb"].shape[1] if "front_rgb" in data else 96))
        wd = int(img.get("width", data["front_rgb"].shape[2] if "front_rgb" in data else 128))
        if env is None:
            cparams = {k: v for k, v in (extra.get("collector_params") or {}).items()}
            collector = make_collector(meta["collector"], meta.get("operator") or {}, **cparams)
            env = make_collection_env(collector, meta["task"], meta["hand"], h, wd,
                                      task_params=extra.get("task_overrides") or None)
        self.env = env
        env.reset(seed=int(meta.get("seed") or 0))
        fp = meta.get("model_fingerprint")
        if fp and fp != model_fingerprint(env):
            warnings.warn("the rebuilt scene differs from the recorded one (model fingerprint mismatch): "
                          "re-rendered frames may differ", stacklevel=2)
        self.model, self.d = env.world.model, mujoco.MjData(env.world.model)
        self.ref = {f: getattr(self.model, f).copy() for f in VISUAL_FIELDS}
        self.changes = extra.get("model_changes") or []
        self._applied = -1
        self.T = int(data["qpos"].shape[0])

    def _apply_changes(self, i: int) -> None:
        if i < self._applied:
            for f in VISUAL_FIELDS:
                getattr(self.model, f)[:] = self.ref[f]
            self._applied = -1
        for frame, f, row, vals in self.changes:
            if self._applied < frame <= i:
                getattr(self.model, f)[row] = vals
        self._applied = i

    def set_frame(self, i: int) -> None:
        d, D = self.d, self.data
        d.qpos[:] = D["qpos"][i]
        d.qvel[:] = D["qvel"][i]
        if "mocap_pos" in D and self.model.nmocap:
            d.mocap_pos[:] = D["mocap_pos"][i]
            d.mocap_quat[:] = D["mocap_quat"][i]
        if "time" in D:
            d.time = float(D["time"][i])
        self._apply_changes(i)
        refresh_kinematics(self.model, d)

    def render(self, i: int, view: str, operator: bool = True) -> np.ndarray:
        self.set_frame(i)
        cams = self.env.world.cameras
        cams.renderer.update_scene(self.d, camera=cams.cam_ids[view], scene_option=render_option(operator))
        return cams.renderer.render().copy()

    def render_all(self, view: str, operator: bool = True) -> np.ndarray:
        opt = render_option(operator)
        cams = self.env.world.cameras
        out = np.empty((self.T, cams.height, cams.width, 3), dtype=np.uint8)
        for i in range(self.T):
            self.set_frame(i)
            cams.renderer.update_scene(self.d, camera=cams.cam_ids[view], scene_option=opt)
            out[i] = cams.renderer.render()
        return out

    def operator_masks(self, view: str) -> np.ndarray:
        ids = operator_geom_ids(self.model)
        cams = self.env.world.cameras
        out = np.zeros((self.T, cams.height, cams.width), dtype=bool)
        if ids.size == 0:
            return out
        opt = render_option(True)
        for i in range(self.T):
            self.set_frame(i)
            out[i] = np.isin(cams.segmentation(self.d, opt)[view], ids)
        return out

    def close(self) -> None:
        self.env.close()


def episode_renderer(meta: dict, episode: Episode | dict) -> EpisodeRenderer:
    """Rebuild the scene of a stored episode (its ``meta``) and re-render its frames."""
    data = episode.data if isinstance(episode, Episode) else episode
    return EpisodeRenderer(meta, data)


class SimReplayContext(PreprocessContext):
    """Privileged preprocessing context of a recorded episode: the stored operator masks and
    clean frames re-rendered from the stored states with the operator's bodies hidden."""

    def __init__(self, episode: Episode, meta: dict | None = None, seed: int | None = None,
                 views=VIEWS):
        self.episode = episode
        self.meta = dict(meta if meta is not None else episode.meta)
        self.views = tuple(views)
        self.seed = int(self.meta.get("seed") or 0) if seed is None else int(seed)
        self._renderer: EpisodeRenderer | None = None
        self._clean: dict[str, np.ndarray] = {}

    def _check_view(self, view: str) -> None:
        if view not in self.views:
            raise ValueError(f"unknown view {view!r}; valid: {list(self.views)}")

    def operator_mask(self, view: str) -> np.ndarray:
        self._check_view(view)
        key = f"operator_mask_{view}"
        if key not in self.episode.data:
            raise MissingOperatorMaskError(f"episode has no {key!r} (recorded without operator segmentation)")
        return np.asarray(self.episode.data[key], dtype=bool)

    def renderer(self) -> EpisodeRenderer:
        if self._renderer is None:
            self._renderer = EpisodeRenderer(self.meta, self.episode.data)
        return self._renderer

    def render_clean(self, view: str) -> np.ndarray:
        self._check_view(view)
        if view not in self._clean:
            self._clean[view] = self.renderer().render_all(view, operator=False)
        return self._clean[view]

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


__all__ = ["EpisodeRenderer", "SimReplayContext", "episode_renderer"]
