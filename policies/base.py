"""The smallest contract every policy of the benchmark fulfils."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np


class Policy:
    """A visuo-tactile policy that maps a short observation history to an action chunk.

    ``obs_history`` is a sequence of ``obs_horizon`` observation dicts, oldest first, each with
    (unbatched) ``front_rgb``/``wrist_rgb`` (H, W, 3) uint8, ``tactile`` (5, 120, 3) float32 N,
    ``ee_pose`` (6,), ``hand_qpos`` (J,). A shorter history is padded by repeating its first frame.
    ``predict`` returns an ``(action_horizon, A)`` float32 numpy array whose row 0 is the action for
    the current time step (A = 6 EE pose + hand actuators + 5 fingertip normal forces).
    """

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode; ``seed`` fixes the policy's sampling noise."""

    def predict(self, obs_history: Sequence[Mapping[str, np.ndarray]]) -> np.ndarray:
        raise NotImplementedError
