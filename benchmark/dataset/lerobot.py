"""Export an episode store as a LeRobotDataset in format v3.0, tactile included.

Layout (LeRobot ``codebase_version`` "v3.0"; one file per kind while it stays small)::

    meta/info.json                      fps, features (dtype, shape, names), paths, totals
    meta/stats.json                     min/max/mean/std/count/q01..q99 per feature (images per channel, in [0, 1])
    meta/tasks.parquet                  task string (index) -> task_index
    meta/episodes/chunk-000/file-000.parquet
                                        per episode: length, frame range, video time range, and
                                        kinedex columns: collector, hand, seed, success, failure_reason,
                                        duration_s, operator (JSON), source_episode
    data/chunk-000/file-000.parquet     one row per frame
    videos/<key>/chunk-000/file-000.mp4 one video per camera, the episodes one after another

Features: ``observation.images.front`` / ``observation.images.wrist`` (video, H x W x 3),
``observation.state`` (ee pose 6 + hand joints, float32), ``observation.tactile`` (5 x 120 x 3
float32, newtons per taxel in each pad frame: normal, shear-x, shear-y), ``observation.fingertip_force``
(5 x 3, N), ``action`` (ee pose 6 + hand actuator targets + 5 fingertip normal forces), and
LeRobot's ``timestamp``, ``frame_index``, ``episode_index``, ``index``, ``task_index``.

The ``lerobot`` package cannot be installed beside this project's torch and gymnasium, so the
format is written with pyarrow and PyAV; ``tests/slow/test_lerobot_export.py`` loads an export
with the real ``LeRobotDataset`` in a separate environment. The output folder appears whole or not
at all (written beside it, then renamed).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np

from .store import EpisodeStore

CODEBASE_VERSION = "v3.0"
CHUNK = "chunk-{chunk_index:03d}/file-{file_index:03d}"
DATA_PATH = "data/" + CHUNK + ".parquet"
VIDEO_PATH = "videos/{video_key}/" + CHUNK + ".mp4"
EPISODES_PATH = "meta/episodes/" + CHUNK + ".parquet"
CAMERAS = {"front_rgb": "observation.images.front", "wrist_rgb": "observation.images.wrist"}
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
REQUIRED = ("action", "ee_pose", "hand_qpos", "tactile", "fingertip_force")
EE_NAMES = ["x", "y", "z", "rx", "ry", "rz"]
FINGER_NAMES = ["thumb", "index", "middle", "ring", "little"]


def _task_text(name: str) -> str:
    from benchmark.tasks import TASKS

    try:
        return TASKS.get(name).description or name
    except KeyError:
        return name


def _hand_names(hand: str, n_joints: int, n_act: int) -> tuple[list[str], list[str]]:
    try:
        from benchmark.sim.robots import HANDS

        spec = HANDS.get(hand)
        return list(spec.joint_names), [a.name for a in spec.actuators]
    except (KeyError, ImportError):
        return [f"joint_{i}" for i in range(n_joints)], [f"actuator_{i}" for i in range(n_act)]


def _stats(x: np.ndarray, image: bool = False) -> dict:
    """LeRobot's per-feature statistics over frames (axis 0): images (N, H, W, 3) per channel in
    [0, 1] with shape (3, 1, 1), other features flattened per frame."""
    n = len(x)
    x = x.reshape(-1, 3).astype(np.float64) / 255.0 if image else x.reshape(n, -1).astype(np.float64)
    out = {"min": x.min(0), "max": x.max(0), "mean": x.mean(0), "std": x.std(0)}
    for q in QUANTILES:
        out[f"q{round(q * 100):02d}"] = np.quantile(x, q, axis=0)
    shape = (3, 1, 1) if image else (-1,)
    return {**{k: v.reshape(shape).tolist() for k, v in out.items()}, "count": [int(n)]}


def _feature_stats(arr: np.ndarray, frame_shape) -> dict:
    s = _stats(arr)
    return {k: (np.asarray(v).reshape(frame_shape).tolist() if k != "count" else v) for k, v in s.items()}


def _arrow_column(a: np.ndarray):
    """Fixed-size lists for vectors, nested lists for 2-D and 3-D frames (LeRobot's Sequence / ArrayND)."""
    import pyarrow as pa

    if a.ndim == 1:
        return pa.array(a)
    flat = pa.array(a.reshape(-1))
    for d in reversed(a.shape[1:]):
        flat = pa.FixedSizeListArray.from_arrays(flat, d)
    if a.ndim == 2:
        return flat
    return flat.cast(_nested_list_type(pa.from_numpy_dtype(a.dtype), a.ndim - 1))


def _nested_list_type(value_type, depth: int):
    import pyarrow as pa

    t = value_type
    for _ in range(depth):
        t = pa.list_(t)
    return t


class _VideoWriter:
    """One mp4 per camera; frames get pts = global frame index in a 1/fps time base, so episode
    ``i`` spans exactly ``[start_i / fps, end_i / fps)`` of the file."""

    def __init__(self, path: Path, fps: int, height: int, width: int, codec: str, crf: int):
        import av

        path.parent.mkdir(parents=True, exist_ok=True)
        self.container = av.open(str(path), mode="w")
        self.stream = self.container.add_stream(codec, rate=fps)
        self.stream.width, self.stream.height = width, height
        self.stream.pix_fmt = "yuv420p"      # the codec's time base is 1/fps (rate), pts count frames
        self.stream.options = {"crf": str(crf), "g": "2", "bf": "0"} if codec == "libx264" else {"crf": str(crf)}
        self.n = 0

    def write(self, frames: np.ndarray) -> None:
        import av

        for img in frames:
            f = av.VideoFrame.from_ndarray(np.ascontiguousarray(img), format="rgb24")
            f.pts = self.n
            self.n += 1
            for packet in self.stream.encode(f):
                self.container.mux(packet)

    def close(self) -> None:
        for packet in self.stream.encode():
            self.container.mux(packet)
        self.container.close()


def export_lerobot(store_path: str | os.PathLike, out_dir: str | os.PathLike, repo_id: str | None = None,
                   include_failures: bool = False, codec: str = "libx264", crf: int = 10,
                   overwrite: bool = False, progress: bool = False) -> dict:
    """Write the store's episodes (only the successful ones unless ``include_failures``) as a
    LeRobotDataset v3.0 under ``out_dir``. Returns a summary: episodes, frames, features, files."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    from benchmark.provenance import provenance

    store = EpisodeStore.open(store_path)
    out = Path(out_dir)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise FileExistsError(f"{out} exists and is not empty: choose another --out or pass --overwrite")
    missing = [k for k in REQUIRED if k not in store.keys]
    if missing:
        raise ValueError(f"episode store {store_path} lacks {missing}; a LeRobot export needs {list(REQUIRED)}")
    picked = store.indices(success_only=not include_failures)
    if not picked:
        n_ok = len(store.indices(success_only=True))
        raise ValueError(f"episode store {store_path} has {len(store)} episodes, {n_ok} successful: nothing to "
                         "export" + ("" if include_failures else " (pass --all to export failed attempts too)"))
    cams = [k for k in CAMERAS if k in store.keys]
    metas = [store.episode_meta(i) for i in picked]
    hand = str(metas[0].get("hand") or store.attrs.get("hand") or "xhand")
    fps = _fps(store, picked[0])

    tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        tasks = sorted({_task_text(str(m.get("task", "unknown"))) for m in metas})
        task_index = {t: i for i, t in enumerate(tasks)}
        cols: dict[str, list[np.ndarray]] = {k: [] for k in ("observation.state", "observation.tactile",
                                                              "observation.fingertip_force", "action")}
        idx_cols: dict[str, list[np.ndarray]] = {k: [] for k in ("timestamp", "frame_index", "episode_index",
                                                                  "index", "task_index")}
        videos: dict[str, _VideoWriter] = {}
        shapes: dict[str, tuple] = {}
        image_stats_src: dict[str, list[np.ndarray]] = {c: [] for c in cams}
        rows = []
        start = 0
        it = enumerate(zip(picked, metas, strict=True))
        if progress:
            from tqdm import tqdm

            it = tqdm(list(it), desc="export", unit="episode")
        for new_i, (src, meta) in it:
            ep = store.get_episode(src, keys=[*REQUIRED, *cams])
            d, T = ep.data, ep.length
            cols["observation.state"].append(np.concatenate([d["ee_pose"], d["hand_qpos"]], 1).astype(np.float32))
            cols["observation.tactile"].append(d["tactile"].astype(np.float32))
            cols["observation.fingertip_force"].append(d["fingertip_force"].astype(np.float32))
            cols["action"].append(d["action"].astype(np.float32))
            idx_cols["timestamp"].append((np.arange(T) / fps).astype(np.float32))
            idx_cols["frame_index"].append(np.arange(T, dtype=np.int64))
            idx_cols["episode_index"].append(np.full(T, new_i, dtype=np.int64))
            idx_cols["index"].append(np.arange(start, start + T, dtype=np.int64))
            task = _task_text(str(meta.get("task", "unknown")))
            idx_cols["task_index"].append(np.full(T, task_index[task], dtype=np.int64))
            row = {"episode_index": new_i, "tasks": [task], "length": T, "dataset_from_index": start,
                   "dataset_to_index": start + T, "data/chunk_index": 0, "data/file_index": 0,
                   "meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0}
            for c in cams:
                frames = d[c]
                if c not in videos:
                    shapes[c] = frames.shape[1:]
                    videos[c] = _VideoWriter(tmp / VIDEO_PATH.format(video_key=CAMERAS[c], chunk_index=0,
                                                                     file_index=0),
                                             fps, frames.shape[1], frames.shape[2], codec, crf)
                videos[c].write(frames)
                image_stats_src[c].append(frames[:: max(1, T // 20)])
                key = CAMERAS[c]
                row.update({f"videos/{key}/chunk_index": 0, f"videos/{key}/file_index": 0,
                            f"videos/{key}/from_timestamp": start / fps,
                            f"videos/{key}/to_timestamp": (start + T) / fps})
            row.update({"collector": str(meta.get("collector", "")), "hand": str(meta.get("hand", hand)),
                        "task": str(meta.get("task", "")), "seed": int(meta.get("seed", -1)),
                        "success": bool(meta.get("success")), "failure_reason": str(meta.get("failure_reason") or ""),
                        "duration_s": float(meta.get("duration_s") or T / fps),
                        "operator": json.dumps(meta.get("operator") or {}, sort_keys=True),
                        "source_episode": int(src)})
            rows.append(row)
            start += T
        for v in videos.values():
            v.close()

        data = {k: np.concatenate(v) for k, v in cols.items()}
        index = {k: np.concatenate(v) for k, v in idx_cols.items()}
        table = pa.table({**{k: _arrow_column(v) for k, v in data.items()},
                          **{k: pa.array(v) for k, v in index.items()}})
        path = tmp / DATA_PATH.format(chunk_index=0, file_index=0)
        path.parent.mkdir(parents=True)
        pq.write_table(table, path)

        ep_path = tmp / EPISODES_PATH.format(chunk_index=0, file_index=0)
        ep_path.parent.mkdir(parents=True)
        pd.DataFrame(rows).to_parquet(ep_path, index=False)
        pd.DataFrame({"task_index": list(range(len(tasks)))}, index=pd.Index(tasks, name="task")).to_parquet(
            tmp / "meta" / "tasks.parquet")

        n_joints = data["observation.state"].shape[1] - len(EE_NAMES)
        n_act = data["action"].shape[1] - len(EE_NAMES) - len(FINGER_NAMES)
        joints, acts = _hand_names(hand, n_joints, n_act)
        features = {
            **{CAMERAS[c]: {"dtype": "video", "shape": list(shapes[c]), "names": ["height", "width", "channels"],
                            "info": {"video.height": int(shapes[c][0]), "video.width": int(shapes[c][1]),
                                     "video.codec": "h264" if codec == "libx264" else codec,
                                     "video.pix_fmt": "yuv420p", "video.is_depth_map": False, "video.fps": fps,
                                     "video.channels": 3, "has_audio": False}} for c in cams},
            "observation.state": {"dtype": "float32", "shape": [6 + n_joints], "names": EE_NAMES + joints},
            "observation.tactile": {"dtype": "float32", "shape": list(data["observation.tactile"].shape[1:]),
                                    "names": ["finger", "taxel", "axis"],
                                    "info": {"unit": "N", "fingers": FINGER_NAMES, "taxel_grid": [10, 12],
                                             "axes": ["normal", "shear_x", "shear_y"], "frame": "pad"}},
            "observation.fingertip_force": {"dtype": "float32", "shape": [5, 3], "names": ["finger", "axis"],
                                            "info": {"unit": "N", "fingers": FINGER_NAMES,
                                                     "axes": ["normal", "shear_x", "shear_y"]}},
            "action": {"dtype": "float32", "shape": [data["action"].shape[1]],
                       "names": EE_NAMES + acts + [f"force_{f}" for f in FINGER_NAMES]},
            "timestamp": {"dtype": "float32", "shape": [1], "names": None},
            "frame_index": {"dtype": "int64", "shape": [1], "names": None},
            "episode_index": {"dtype": "int64", "shape": [1], "names": None},
            "index": {"dtype": "int64", "shape": [1], "names": None},
            "task_index": {"dtype": "int64", "shape": [1], "names": None},
        }
        info = {"codebase_version": CODEBASE_VERSION, "robot_type": f"franka_panda_{hand}",
                "total_episodes": len(rows), "total_frames": int(start), "total_tasks": len(tasks),
                "chunks_size": 1000, "data_files_size_in_mb": 100, "video_files_size_in_mb": 200, "fps": fps,
                "splits": {"train": f"0:{len(rows)}"}, "data_path": DATA_PATH,
                "video_path": VIDEO_PATH if cams else None, "features": features,
                "kinedex_bench": {"repo_id": repo_id or out.name, "source_store": str(Path(store_path).resolve()),
                                  "includes_failures": bool(include_failures),
                                  "exported_by": provenance(), "store_created_by": store._manifest.get("created_by")}}
        (tmp / "meta" / "info.json").write_text(json.dumps(info, indent=4))
        stats = {k: _feature_stats(v, v.shape[1:]) for k, v in data.items()}
        stats.update({k: _feature_stats(v.astype(np.float64)[:, None], (1,)) for k, v in index.items()})
        stats.update({CAMERAS[c]: _stats(np.concatenate(image_stats_src[c]), image=True) for c in cams})
        (tmp / "meta" / "stats.json").write_text(json.dumps(stats, indent=1))
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"out": str(out), "repo_id": repo_id or out.name, "episodes": len(rows), "frames": int(start),
            "fps": fps, "tasks": tasks, "videos": [CAMERAS[c] for c in cams],
            "features": sorted(features), "skipped_failures": 0 if include_failures else len(store) - len(picked)}


def _fps(store: EpisodeStore, i: int) -> int:
    if "time" in store.keys:
        t = store.get_episode(i, keys=["time"]).data["time"]
        if len(t) > 1:
            return int(round(1.0 / float(np.median(np.diff(t)))))
    from benchmark.sim.world import POLICY_HZ

    return int(store.attrs.get("fps", POLICY_HZ))


#: export formats by name
EXPORTERS = {"lerobot": export_lerobot}
