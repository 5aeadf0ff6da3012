"""Recording episodes, and re-rendering them from the stored simulator states.

:class:`Recorder` captures one frame per policy step (10 Hz): observations, both camera images
(rendered with the operator's bodies when the collector has them), the simulator state (``qpos``,
``qvel``, ``mocap_pos``, ``mocap_quat``), per-frame operator masks from segmentation rendering
(pixels of geoms named ``operator_*``) and any run-time change a task made to the model's visual
arrays (kept in the metadata). Before each frame the kinematics are recomputed from ``qpos`` and
the mocap poses (``mj_kinematics``, ``mj_comPos``, ``mj_camlight``), so that re-rendering a
stored state reproduces the stored frame exactly.

:class:`EpisodeRenderer` (``episode_renderer(meta, episode)``) rebuilds the collection env from
the metadata and renders any frame with the operator visible or hidden (geom group 5 off).
:class:`SimReplayContext` wraps it in the preprocessing context protocol
(:class:`benchmark.preprocess.base.PreprocessContext`): ``views``, ``seed``,
``operator_mask(view) -> (T, H, W) bool`` and ``render_clean(view) -> (T, H, W, 3) uint8``.
"""

from __future__ import annotations

import hashlib
import warnings
from collections import defaultdict

import mujoco
import numpy as np

from benchmark.dataset import Episode
from benchmark.preprocess.base import MissingOperatorMaskError, MissingSimStateError, PreprocessContext
from benchmark.sim.cameras import CAMERAS

from .operator.body import GROUP, operator_geom_ids

VIEWS = CAMERAS
#: model arrays a task may change at run time that change what the cameras see
VISUAL_FIELDS = ("geom_pos", "geom_quat", "geom_size", "geom_rgba", "body_pos", "body_quat")


def render_option(operator_visible: bool) -> mujoco.MjvOption:
    opt = mujoco.MjvOption()
    opt.geomgroup[GROUP] = 1 if operator_visible else 0
    return opt


def refresh_kinematics(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Positions of everything the cameras see, from ``qpos`` and the mocap poses alone."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_camlight(model, data)


def model_fingerprint(env) -> str:
    """sha256 of the compiled scene's XML (independent of run-time changes to the model)."""
    w = env.world
    cached = getattr(w, "_kinedex_fingerprint", None)
    if cached is None:
        cached = hashlib.sha256(w.spec.to_xml().encode()).hexdigest()
        w._kinedex_fingerprint = cached
    return cached


def fingertip_forces(world) -> np.ndarray:
    """(5, 3) fingertip force per pad (normal, shear-x, shear-y), N, without spreading taxels."""
    fw, _, _ = world.tactile.contacts(world.data)
    total = fw.sum(axis=1)                                              # (5, 3) world
    R = world.data.site_xmat[world.tactile.site_ids].reshape(-1, 3, 3)
    loc = np.einsum("pi,pij->pj", total, R)
    return np.stack([-loc[:, 0], loc[:, 2], loc[:, 1]], axis=1)


class ModelChanges:
    """Tracks run-time changes of the model's visual arrays as [frame, field, row, values]."""

    def __init__(self, model: mujoco.MjModel):
        self.last = {f: getattr(model, f).copy() for f in VISUAL_FIELDS}
        self.changes: list[list] = []

    def check(self, frame: int, model: mujoco.MjModel) -> None:
        for f in VISUAL_FIELDS:
            a = getattr(model, f)
            if not np.array_equal(a, self.last[f]):
                rows = np.flatnonzero(np.any(a != self.last[f], axis=1))
                for r in rows:
                    self.changes.append([int(frame), f, int(r), a[r].tolist()])
                self.last[f][rows] = a[rows]


class Recorder:
    """Frames of one attempt; ``bodies``: the operator's visual bodies (or None)."""

    def __init__(self, env, bodies=None):
        self.env = env
        self.world = env.world
        self.bodies = bodies
        self.option = render_option(bodies is not None)
        self.op_geoms = operator_geom_ids(self.world.model) if bodies is not None else np.zeros(0, np.int64)
        self.frames: dict[str, list] = defaultdict(list)
        self.hand_ctrl: list[np.ndarray] = []
        self.changes: ModelChanges | None = None

    def start(self) -> None:
        """Call right after the env's reset (the reference for model changes)."""
        self.changes = ModelChanges(self.world.model)

    def frame(self, phase: int) -> dict:
        w = self.world
        m, d = w.model, w.data
        if self.changes is None:
            self.start()
        refresh_kinematics(m, d)
        if self.bodies is not None:
            self.bodies.update(m, d)
            refresh_kinematics(m, d)
        obs = w.observe(render=False)
        rgb = w.cameras.rgb(d, self.option)
        fr = self.frames
        for cam in VIEWS:
            fr[f"{cam}_rgb"].append(rgb[cam])
        if self.op_geoms.size:
            seg = w.cameras.segmentation(d, self.option)
            for cam in VIEWS:
                fr[f"operator_mask_{cam}"].append(np.isin(seg[cam], self.op_geoms))
        else:
            for cam in VIEWS:
                fr[f"operator_mask_{cam}"].append(np.zeros((w.cfg.height, w.cfg.width), dtype=bool))
        for k in ("tactile", "fingertip_force", "ee_pose", "hand_qpos"):
            fr[k].append(obs[k])
        fr["qpos"].append(d.qpos.copy())
        fr["qvel"].append(d.qvel.copy())
        fr["mocap_pos"].append(d.mocap_pos.copy())
        fr["mocap_quat"].append(d.mocap_quat.copy())
        fr["time"].append(float(d.time))
        fr["phase"].append(int(phase))
        self.hand_ctrl.append(w.hand_ctrl_measured())
        self.changes.check(len(fr["time"]) - 1, m)
        obs.update({f"{c}_rgb": rgb[c] for c in VIEWS})
        return obs

    def __len__(self) -> int:
        return len(self.frames["time"])

    def arrays(self, actions) -> dict[str, np.ndarray]:
        fr = self.frames
        T = len(self)
        actions = np.asarray(actions, dtype=np.float32)
        if actions.shape[0] != T:
            raise ValueError(f"{actions.shape[0]} actions for {T} frames")
        out = {f"{c}_rgb": np.stack(fr[f"{c}_rgb"]).astype(np.uint8) for c in VIEWS}
        out["tactile"] = np.stack(fr["tactile"]).astype(np.float32)
        out["fingertip_force"] = np.stack(fr["fingertip_force"]).astype(np.float32)
        out["ee_pose"] = np.stack(fr["ee_pose"]).astype(np.float32)
        out["hand_qpos"] = np.stack(fr["hand_qpos"]).astype(np.float32)
        out["action"] = actions
        for k in ("qpos", "qvel", "mocap_pos", "mocap_quat"):
            out[k] = np.stack(fr[k]).astype(np.float64)
        out["time"] = np.asarray(fr["time"], dtype=np.float64)
        out["phase"] = np.asarray(fr["phase"], dtype=np.int16)
        for c in VIEWS:
            out[f"operator_mask_{c}"] = np.stack(fr[f"operator_mask_{c}"]).astype(bool)
        return out

    def measured_actions(self) -> np.ndarray:
        """Kinesthetic actions: the *next* frame's measured tcp pose, actuated-joint positions and
        fingertip normal forces (the last frame repeats itself)."""
        ee = np.stack(self.frames["ee_pose"]).astype(np.float64)
        hand = np.stack(self.hand_ctrl)
        f = np.stack(self.frames["fingertip_force"])[:, :, 0].astype(np.float64)
        a = np.concatenate([ee, hand, f], axis=1)
        return np.concatenate([a[1:], a[-1:]], axis=0).astype(np.float32)


def build_meta(env, collector, task_name: str, seed: int, success: bool, failure_reason: str | None,
               duration_s: float, info: dict, recorder: Recorder | None = None) -> dict:
    import dataclasses

    from benchmark import __version__

    w = env.world
    task = env.task
    try:
        task_params = dataclasses.asdict(task.params)
    except TypeError:
        task_params = {}
    return {
        "task": task_name, "collector": collector.name, "hand": w.hand.name, "seed": int(seed),
        "success": bool(success), "failure_reason": None if success else (failure_reason or "unknown"),
        "duration_s": float(duration_s), "operator": collector.operator.to_dict(),
        "model_fingerprint": model_fingerprint(env), "collector_info": info, "version": __version__,
        "extra": {
            "image": {"height": int(w.cfg.height), "width": int(w.cfg.width)},
            "cameras": list(VIEWS),
            "task_params": task_params,
            "task_overrides": dict(getattr(env, "kinedex_task_params", {}) or {}),
            "collector_params": collector.collector_params(),
            "force_control": bool(w.cfg.force_control),
            "model_changes": [] if recorder is None or recorder.changes is None else recorder.changes.changes,
        },
    }


# ---------------------------------------------------------------------------------------- replay
class EpisodeRenderer:
    """Re-renders an episode's frames from its stored simulator states."""

    def __init__(self, meta: dict, data: dict, env=None):
        from . import make_collection_env, make_collector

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


__all__ = ["EpisodeRenderer", "ModelChanges", "Recorder", "SimReplayContext", "VIEWS", "build_meta",
           "episode_renderer", "fingertip_forces", "model_fingerprint", "refresh_kinematics", "render_option"]
