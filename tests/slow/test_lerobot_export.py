"""The LeRobotDataset v3.0 export loads with the real LeRobot loader (lerobot 0.4.4 in a throwaway
environment of its own, built by ``lerobot_env/build.sh`` on first use; set KINEDEX_LEROBOT_ENV to
reuse one), and what it returns equals the episode store: actions, state and tactile exactly, the
video frames within H.264's loss."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from benchmark.dataset import EpisodeStore

HERE = Path(__file__).parent / "lerobot_env"
VENV = Path(os.environ.get("KINEDEX_LEROBOT_ENV", "/tmp/kinedex-lerobot-env"))


@pytest.fixture(scope="module")
def lerobot_python():
    if not (VENV / ".kinedex-ready").exists():
        subprocess.run(["bash", str(HERE / "build.sh"), str(VENV)], check=True, timeout=1800)
    return str(VENV / "bin" / "python")


def test_the_real_lerobot_loader_reads_the_export(tmp_path, lerobot_python):
    store = tmp_path / "oracle.zarr"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    subprocess.run([sys.executable, "-m", "benchmark", "collect", "--task", "bottle_picking", "--collector", "oracle",
                    "--hand", "xhand", "--episodes", "2", "--height", "48", "--width", "64", "--out", str(store),
                    "--json"], check=True, env=env, capture_output=True)
    out = tmp_path / "lerobot"
    r = subprocess.run([sys.executable, "-m", "benchmark", "export", "--dataset", str(store), "--format", "lerobot",
                        "--out", str(out), "--repo-id", "kinedex/bottle_picking", "--json"],
                       check=True, env=env, capture_output=True, text=True)
    summary = json.loads(r.stdout)
    assert summary["episodes"] == 2
    dump = tmp_path / "loaded.npz"
    lenv = {**os.environ, "HF_HUB_OFFLINE": "1", "HF_HOME": str(tmp_path / "hf")}
    r = subprocess.run([lerobot_python, str(HERE / "load_export.py"), "kinedex/bottle_picking", str(out), str(dump)],
                       env=lenv, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    got = np.load(dump)
    assert str(got["codebase_version"]) == "v3.0" and int(got["num_episodes"]) == 2 and int(got["fps"]) == 10
    assert set(got["video_keys"]) == {"observation.images.front", "observation.images.wrist"}

    st = EpisodeStore.open(store)
    eps = [st.get_episode(i) for i in range(len(st))]
    cat = {k: np.concatenate([e.data[k] for e in eps]) for k in ("action", "tactile", "fingertip_force",
                                                                  "front_rgb", "wrist_rgb")}
    state = np.concatenate([np.concatenate([e.data["ee_pose"], e.data["hand_qpos"]], 1) for e in eps])
    assert len(got["action"]) == len(cat["action"]) == summary["frames"]
    np.testing.assert_array_equal(got["action"], cat["action"])
    np.testing.assert_array_equal(got["observation__tactile"], cat["tactile"])
    np.testing.assert_array_equal(got["observation__fingertip_force"], cat["fingertip_force"])
    np.testing.assert_array_equal(got["observation__state"], state)
    assert got["episode_index"].tolist() == sum(([i] * e.length for i, e in enumerate(eps)), [])
    # LeRobot returns images as (C, H, W) float in [0, 1]
    for key, ours in (("front", cat["front_rgb"]), ("wrist", cat["wrist_rgb"])):
        img = np.transpose(got[f"observation__images__{key}"], (0, 2, 3, 1)) * 255.0
        assert img.shape == ours.shape
        assert np.abs(img - ours.astype(np.float64)).mean() < 4.0, key
    assert "bottle" in str(got["task"][0])
