"""Shared fixtures: two torch threads, synthetic replay buffers shaped like the simulator's."""

from __future__ import annotations

import os

import numpy as np
import pytest
import torch

# at most two torch threads in all: one per pytest-xdist worker, two in a plain run
torch.set_num_threads(1 if os.environ.get("PYTEST_XDIST_WORKER") else 2)

N_JOINTS = 12
ACTION_DIM = 6 + N_JOINTS + 5  # xhand: EE pose + joints + fingertip normal forces


def synthetic_buffer(
    episode_lengths=(12, 9), hw=(32, 48), n_joints=N_JOINTS, seed=0, constant_dims=False
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """A replay buffer with every simulator key; the action is a smooth function of the state."""
    rng = np.random.default_rng(seed)
    t = int(sum(episode_lengths))
    h, w = hw
    ee = rng.normal(size=(t, 6)).astype(np.float32)
    q = rng.normal(size=(t, n_joints)).astype(np.float32)
    if constant_dims:
        ee[:, 2] = 0.5
    force = np.abs(rng.normal(size=(t, 5, 3))).astype(np.float32)
    arrays = {
        "front_rgb": rng.integers(0, 256, size=(t, h, w, 3), dtype=np.uint8),
        "wrist_rgb": rng.integers(0, 256, size=(t, h, w, 3), dtype=np.uint8),
        "tactile": np.abs(rng.normal(size=(t, 5, 120, 3))).astype(np.float32),
        "fingertip_force": force,
        "ee_pose": ee,
        "hand_qpos": q,
        "action": np.concatenate([ee + 0.1, q * 0.5, force[:, :, 2]], axis=1).astype(np.float32),
    }
    return arrays, np.cumsum(episode_lengths)


@pytest.fixture
def buffer():
    return synthetic_buffer()


@pytest.fixture
def make_buffer():
    return synthetic_buffer


@pytest.fixture
def make_history():
    return obs_history


def obs_history(arrays, t=3, horizon=2):
    """The last ``horizon`` observation dicts up to time ``t`` of a buffer."""
    keys = ("front_rgb", "wrist_rgb", "tactile", "fingertip_force", "ee_pose", "hand_qpos")
    return [{k: arrays[k][i] for k in keys} for i in range(t - horizon + 1, t + 1)]
