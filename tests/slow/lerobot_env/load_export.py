"""Run in the LeRobot environment: load an export with the real LeRobotDataset and dump what it
returns, so the kinedex-bench side can compare it with the episode store.

    python load_export.py REPO_ID ROOT OUT.npz
"""

import socket
import sys

import numpy as np


def _no_network(self, addr):   # a complete local dataset must load without the Hub
    raise RuntimeError(f"LeRobotDataset tried the network ({addr})")


socket.socket.connect = _no_network

from lerobot.datasets.lerobot_dataset import LeRobotDataset  # noqa: E402

repo_id, root, out = sys.argv[1:4]
ds = LeRobotDataset(repo_id, root=root, video_backend="torchcodec")
keys = ["action", "observation.state", "observation.tactile", "observation.fingertip_force",
        "observation.images.front", "observation.images.wrist", "episode_index", "frame_index", "timestamp"]
rows = [ds[i] for i in range(len(ds))]
arrays = {k.replace(".", "__"): np.stack([r[k].numpy() for r in rows]) for k in keys}
arrays["task"] = np.array([r["task"] for r in rows])
np.savez(out, num_episodes=ds.num_episodes, fps=ds.fps, video_keys=np.array(ds.meta.video_keys),
         codebase_version=ds.meta.info["codebase_version"], **arrays)
print(f"loaded {len(ds)} frames of {ds.num_episodes} episodes with LeRobotDataset")
