"""LeRobotDataset v3.0 export: the layout LeRobot reads, the store's numbers unchanged in the
parquet data, video frames close to the recorded ones, successes only unless asked. (The slow test
tests/slow/test_lerobot_export.py loads an export with the real LeRobot loader.)"""

import json
import subprocess
import sys

import av
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from benchmark.dataset import Episode, EpisodeStore
from benchmark.dataset.lerobot import export_lerobot

H, W = 48, 64


def _episode(seed, T, success):
    r = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:H, 0:W]
    frames = np.stack([np.stack([(xx * 4 + t * 3) % 256, (yy * 5 + seed * 40) % 256,
                                 np.full_like(xx, 60 + t)], -1) for t in range(T)]).astype(np.uint8)
    data = {"front_rgb": frames, "wrist_rgb": frames[:, ::-1].copy(),
            "tactile": r.random((T, 5, 120, 3), dtype=np.float32), "fingertip_force": r.random((T, 5, 3),
                                                                                                dtype=np.float32),
            "ee_pose": r.random((T, 6), dtype=np.float32), "hand_qpos": r.random((T, 12), dtype=np.float32),
            "action": r.random((T, 23), dtype=np.float32), "time": np.arange(T) * 0.1}
    meta = {"success": success, "task": "cup_picking", "collector": "kinesthetic", "hand": "xhand", "seed": seed,
            "duration_s": T * 0.1, "operator": {"video_delay_ms": 120.0}}
    if not success:
        meta["failure_reason"] = "cup_crushed"
    return Episode(data, meta)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("s") / "store.zarr"
    st = EpisodeStore.create(path, {"hand": "xhand"})
    for seed, T, ok in ((0, 12, True), (1, 9, False), (2, 15, True)):
        st.append(_episode(seed, T, ok))
    return path


def test_export_writes_lerobot_v3_with_tactile_and_videos(store, tmp_path):
    out = tmp_path / "lr"
    s = export_lerobot(store, out, repo_id="kinedex/cup")
    assert s["episodes"] == 2 and s["frames"] == 27 and s["skipped_failures"] == 1
    info = json.loads((out / "meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["fps"] == 10 and info["total_episodes"] == 2
    f = info["features"]
    assert f["observation.tactile"] == {**f["observation.tactile"], "dtype": "float32", "shape": [5, 120, 3]}
    assert f["observation.tactile"]["info"]["unit"] == "N"
    assert f["observation.images.front"]["dtype"] == "video" and f["observation.images.wrist"]["shape"] == [H, W, 3]
    assert f["observation.state"]["shape"] == [18] and f["action"]["shape"] == [23]
    assert len(f["action"]["names"]) == 23 and f["observation.state"]["names"][:3] == ["x", "y", "z"]
    for rel in ("meta/stats.json", "meta/tasks.parquet", "meta/episodes/chunk-000/file-000.parquet",
                "data/chunk-000/file-000.parquet", "videos/observation.images.front/chunk-000/file-000.mp4",
                "videos/observation.images.wrist/chunk-000/file-000.mp4"):
        assert (out / rel).is_file(), rel
    assert info["kinedex_bench"]["exported_by"]["versions"]["mujoco"]

    # the parquet rows are the store's frames, bit for bit, in episode order
    st = EpisodeStore.open(store)
    table = pq.read_table(out / "data/chunk-000/file-000.parquet").to_pandas()
    eps = [st.get_episode(i) for i in (0, 2)]
    np.testing.assert_array_equal(np.stack(table["observation.tactile"].map(lambda a: np.stack([np.stack(r)
                                                                                                for r in a]))),
                                  np.concatenate([e.data["tactile"] for e in eps]))
    np.testing.assert_array_equal(np.stack(table["action"]), np.concatenate([e.data["action"] for e in eps]))
    state = np.concatenate([np.concatenate([e.data["ee_pose"], e.data["hand_qpos"]], 1) for e in eps])
    np.testing.assert_array_equal(np.stack(table["observation.state"]), state)
    assert table["episode_index"].tolist() == [0] * 12 + [1] * 15 and table["index"].tolist() == list(range(27))
    np.testing.assert_allclose(table["timestamp"][12:], np.arange(15) / 10, atol=1e-6)

    ep = pd.read_parquet(out / "meta/episodes/chunk-000/file-000.parquet")
    assert ep["dataset_from_index"].tolist() == [0, 12] and ep["dataset_to_index"].tolist() == [12, 27]
    assert ep["videos/observation.images.front/from_timestamp"].tolist() == [0.0, 1.2]
    assert ep["success"].tolist() == [True, True] and ep["collector"].tolist() == ["kinesthetic"] * 2
    assert ep["source_episode"].tolist() == [0, 2] and json.loads(ep["operator"][0]) == {"video_delay_ms": 120.0}
    tasks = pd.read_parquet(out / "meta/tasks.parquet")
    assert list(tasks.index) == [ep["tasks"][0][0]] and "cup" in tasks.index[0]

    # every video frame is at k / fps and close to the recorded image (lossy h264, 4:2:0 chroma)
    c = av.open(str(out / "videos/observation.images.front/chunk-000/file-000.mp4"))
    frames = [(float(fr.pts * fr.time_base), fr.to_ndarray(format="rgb24")) for fr in c.decode(video=0)]
    assert [round(t, 6) for t, _ in frames] == [round(k / 10, 6) for k in range(27)]
    dec = np.stack([im for _, im in frames]).astype(int)
    assert np.abs(dec - np.concatenate([e.data["front_rgb"] for e in eps]).astype(int)).mean() < 4.0
    stats = json.loads((out / "meta/stats.json").read_text())
    assert np.array(stats["observation.tactile"]["mean"]).shape == (5, 120, 3)
    assert np.array(stats["observation.images.front"]["mean"]).shape == (3, 1, 1)
    assert stats["action"]["count"] == [27]


def test_failures_only_when_asked_and_flagged(store, tmp_path):
    s = export_lerobot(store, tmp_path / "all", include_failures=True)
    assert s["episodes"] == 3 and s["frames"] == 36
    ep = pd.read_parquet(tmp_path / "all/meta/episodes/chunk-000/file-000.parquet")
    assert ep["success"].tolist() == [True, False, True]
    assert ep["failure_reason"].tolist() == ["", "cup_crushed", ""]


def test_bad_requests_are_refused_with_what_is_valid(store, tmp_path):
    out = tmp_path / "x"
    export_lerobot(store, out)
    with pytest.raises(FileExistsError, match="--overwrite"):
        export_lerobot(store, out)
    export_lerobot(store, out, overwrite=True)
    only_failures = tmp_path / "f.zarr"
    EpisodeStore.create(only_failures, {}).append(_episode(5, 4, False))
    with pytest.raises(ValueError, match="--all"):
        export_lerobot(only_failures, tmp_path / "y")
    assert not (tmp_path / "y").exists() and not list(tmp_path.glob(".y.tmp*"))
    r = subprocess.run([sys.executable, "-m", "benchmark", "export", "--dataset", str(store), "--format", "rlds",
                        "--out", str(tmp_path / "z")], capture_output=True, text=True)
    assert r.returncode == 2 and "valid formats: lerobot" in r.stderr
