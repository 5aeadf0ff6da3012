"""Windowed sequence dataset over the Diffusion-Policy replay-buffer layout.

A replay buffer is ``arrays`` - a dict of (T_total, ...) arrays concatenated over episodes (numpy,
or anything sliceable like a zarr array) - plus ``episode_ends``: cumulative end indices, like zarr
``meta/episode_ends`` (episode i spans ``[episode_ends[i-1], episode_ends[i])``).

Sample ``i`` is global time step ``t = i`` of its episode [s, e):
    obs    frames  t - To + 1 ... t        (indices below s repeat frame s)
    action frames  t ... t + Ta - 1        (indices from e on repeat frame e - 1)
so the observation window ends at the current step and the action chunk starts there, padded at the
episode borders by repeating the first/last frame like Diffusion Policy's ``SequenceSampler``.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence

import numpy as np
import torch

OBS_KEYS = ("front_rgb", "wrist_rgb", "tactile", "fingertip_force", "ee_pose", "hand_qpos", "object_state")


def _check(arrays: Mapping[str, np.ndarray], episode_ends: np.ndarray) -> np.ndarray:
    ends = np.asarray(episode_ends, dtype=np.int64).reshape(-1)
    if len(ends) == 0 or np.any(np.diff(np.concatenate([[0], ends])) <= 0):
        raise ValueError("episode_ends must be a non-empty, strictly increasing list of positive ends")
    for k, v in arrays.items():
        if v.shape[0] != ends[-1]:
            raise ValueError(f"arrays[{k!r}] has {v.shape[0]} steps but episode_ends[-1] = {ends[-1]}")
    return ends


class SequenceDataset(torch.utils.data.Dataset):
    """``ds[i]`` -> {obs key: (To, ...) array, "action": (Ta, A) array}; one sample per time step."""

    def __init__(
        self,
        arrays: Mapping[str, np.ndarray],
        episode_ends: Sequence[int] | np.ndarray,
        obs_keys: Sequence[str],
        obs_horizon: int = 2,
        action_horizon: int = 16,
        action_key: str = "action",
    ):
        missing = [k for k in (*obs_keys, action_key) if k not in arrays]
        if missing:
            raise KeyError(f"replay buffer lacks {missing}; it has {sorted(arrays)}")
        self.arrays = {k: arrays[k] for k in (*obs_keys, action_key)}
        self.episode_ends = _check(self.arrays, episode_ends)
        self.obs_keys, self.action_key = tuple(obs_keys), action_key
        self.obs_horizon, self.action_horizon = obs_horizon, action_horizon
        starts = np.concatenate([[0], self.episode_ends[:-1]])
        lens = self.episode_ends - starts
        self._start = np.repeat(starts, lens)  # (T_total,) episode start of each step
        self._end = np.repeat(self.episode_ends, lens)

    def __len__(self) -> int:
        return int(self.episode_ends[-1])

    @property
    def action_dim(self) -> int:
        return int(self.arrays[self.action_key].shape[-1])

    def indices(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Global frame indices (To,), (Ta,) of sample ``i`` after border padding."""
        s, e = self._start[i], self._end[i]
        obs_idx = np.clip(np.arange(i - self.obs_horizon + 1, i + 1), s, e - 1)
        act_idx = np.clip(np.arange(i, i + self.action_horizon), s, e - 1)
        return obs_idx, act_idx

    @staticmethod
    def _take(arr, idx: np.ndarray) -> np.ndarray:
        lo, hi = int(idx.min()), int(idx.max()) + 1  # one contiguous read (works for zarr too)
        return np.asarray(arr[lo:hi])[idx - lo]

    def __getitem__(self, i: int) -> dict[str, np.ndarray]:
        if not 0 <= i < len(self):
            raise IndexError(i)
        obs_idx, act_idx = self.indices(i)
        out = {k: self._take(self.arrays[k], obs_idx) for k in self.obs_keys}
        out[self.action_key] = self._take(self.arrays[self.action_key], act_idx).astype(np.float32)
        return out


def object_relative(object_state, ee_pose, dims: Sequence[int]):
    """(..., 3 * len(dims)): each object's position (``object_state[..., i:i+3]`` for i in ``dims``)
    minus the tcp's (``ee_pose[..., :3]``), in metres, world frame; numpy or torch alike."""
    parts = [object_state[..., i : i + 3] - ee_pose[..., :3] for i in dims]
    return torch.cat(parts, -1) if isinstance(object_state, torch.Tensor) else np.concatenate(parts, -1)


def proprio_dim(arrays: Mapping[str, np.ndarray], keys: Sequence[str] = ("ee_pose", "hand_qpos")) -> int:
    return int(sum(int(np.prod(arrays[k].shape[1:])) for k in keys))


def select_variant_images(arrays: Mapping[str, np.ndarray], inpainting: bool, cameras=("front", "wrist")) -> dict:
    """Pick the frames a variant trains on: with ``inpainting``, ``{cam}_rgb_inpainted`` (if the
    buffer has it) replaces ``{cam}_rgb``; without, the raw ``{cam}_rgb`` is kept. A buffer that
    already holds only inpainted (or only raw) frames under ``{cam}_rgb`` passes through unchanged.
    """
    out = dict(arrays)
    for cam in cameras:
        key = f"{cam}_rgb"
        if inpainting and f"{key}_inpainted" in arrays:
            out[key] = arrays[f"{key}_inpainted"]
        out.pop(f"{key}_inpainted", None)
    return out


def load_replay_buffer(path: str, keys: Sequence[str] | None = None, in_memory: bool = True):
    """Read a zarr replay buffer (``data/<key>``, ``meta/episode_ends``) -> (arrays, episode_ends)."""
    import zarr

    root = zarr.open_group(str(path), mode="r")
    data = root["data"]
    names = list(keys) if keys is not None else [k for k, _ in data.arrays()]
    arrays = {k: (np.asarray(data[k][:]) if in_memory else data[k]) for k in names}
    return arrays, np.asarray(root["meta"]["episode_ends"][:], dtype=np.int64)


def dataset_fingerprint(arrays: Mapping[str, np.ndarray], episode_ends, n_samples: int = 64) -> str:
    """sha256 over sorted keys, shapes, dtypes, ``n_samples`` evenly strided frames of each array
    and ``episode_ends``: cheap on large buffers, changes with any reshaping or re-segmentation."""
    h = hashlib.sha256()
    ends = np.asarray(episode_ends, dtype=np.int64)
    h.update(b"episode_ends" + ends.tobytes())
    for k in sorted(arrays):
        arr = arrays[k]
        h.update(f"{k}|{tuple(arr.shape)}|{np.dtype(arr.dtype).str}".encode())
        n = arr.shape[0]
        if n:
            idx = np.unique(np.linspace(0, n - 1, min(n, n_samples)).astype(np.int64))
            for i in idx:
                h.update(np.ascontiguousarray(np.asarray(arr[int(i)])).tobytes())
    return h.hexdigest()
