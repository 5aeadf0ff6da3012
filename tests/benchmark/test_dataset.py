"""Tests of the episode store (benchmark.dataset)."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import zarr

from benchmark.dataset import (
    Episode,
    EpisodeError,
    EpisodeStore,
    StoreError,
    StoreLockedError,
    store_summary,
)
from benchmark.dataset._format import MANIFEST_NAME, WriterLock

REPO = Path(__file__).resolve().parents[2]


def make_ep(T: int, seed: int, success: bool = True, img=(96, 128), **meta) -> Episode:
    """Deterministic episode: content is a function of (T, seed) only (also used by child processes)."""
    r = np.random.default_rng(seed)
    h, w = img
    data = {
        "front_rgb": r.integers(0, 255, (T, h, w, 3), dtype=np.uint8),
        "wrist_rgb": r.integers(0, 255, (T, h, w, 3), dtype=np.uint8),
        "tactile": r.random((T, 5, 120, 3), dtype=np.float32),
        "fingertip_force": r.random((T, 5, 3), dtype=np.float32),
        "ee_pose": r.random((T, 6)),
        "hand_qpos": r.random((T, 12)),
        "action": r.random((T, 23), dtype=np.float32),
        "qpos": r.random((T, 30)),
        "qvel": r.random((T, 29)),
        "time": np.arange(T) * 0.05,
    }
    m = {"success": success, "seed": seed, "task": "pour", "collector": "kinesthetic", "hand": "inspire"}
    if not success:
        m["failure_reason"] = "object_dropped"
    m.update(meta)
    return Episode(data, m)


def assert_ep_equal(a: Episode, b: Episode) -> None:
    assert set(a.data) == set(b.data)
    for k in a.data:
        assert a.data[k].dtype == b.data[k].dtype, k
        np.testing.assert_array_equal(a.data[k], b.data[k], err_msg=k)


def tree_hash(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def run_child(code: str, *args: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=f"{REPO}{os.pathsep}{Path(__file__).parent}")
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code), *args], env=env, cwd=REPO)


def wait_for(pred, timeout=30.0):
    t0 = time.monotonic()
    while not pred():
        assert time.monotonic() - t0 < timeout, "timed out waiting for the child process"
        time.sleep(0.01)


# --------------------------------------------------------------------------- round trip / layout
@pytest.mark.parametrize("zarr_format", [2, 3])
def test_round_trip_arrays_and_metas(tmp_path, zarr_format):
    path = tmp_path / "s.zarr"
    st = EpisodeStore.create(path, {"hand": "inspire", "fps": 20}, zarr_format=zarr_format)
    eps = [make_ep(7, 0), make_ep(5, 1, success=False), make_ep(9, 2, operator={"gain": np.float32(0.5)})]
    assert [st.append(e) for e in eps] == [0, 1, 2]

    ro = EpisodeStore.open(path)  # fresh process view, read-only
    assert len(ro) == 3 and ro.attrs == {"hand": "inspire", "fps": 20}
    assert ro.keys == list(eps[0].data)
    np.testing.assert_array_equal(ro.episode_ends, [7, 12, 21])
    for i, e in enumerate(eps):
        got = ro.get_episode(i)
        assert got.length == e.length
        assert_ep_equal(got, e)
        for k, v in e.meta.items():
            if k != "operator":
                assert got.meta[k] == v
    assert ro.episode_meta(2)["operator"] == {"gain": 0.5}
    m = ro.episode_meta(0)
    assert m["failure_reason"] is None and m["version"] and m["recorded_at"] and m["extra"] == {}
    # every episode and the store itself say which simulator and libraries made them
    from benchmark.provenance import TRACKED, versions

    assert m["provenance"]["versions"] == versions() and set(TRACKED) <= set(m["provenance"]["versions"])
    created = json.loads((path / MANIFEST_NAME).read_text())["created_by"]
    assert created["versions"]["mujoco"] == versions()["mujoco"] and "git_commit" in created
    assert ro.episode_meta(1)["failure_reason"] == "object_dropped"
    assert_ep_equal(ro.get_episode(-1), eps[2])
    sub = ro.get_episode(1, keys=["qpos", "action"])
    assert set(sub.data) == {"qpos", "action"} and sub.data["qpos"].dtype == np.float64
    with pytest.raises(IndexError):
        ro.get_episode(3)
    with pytest.raises(KeyError, match="nope"):
        ro.get_episode(0, keys=["nope"])
    with pytest.raises(StoreError, match="read-only"):
        ro.append(eps[0])


def test_diffusion_policy_layout_readable_with_plain_zarr(tmp_path):
    path = tmp_path / "s.zarr"
    st = EpisodeStore.create(path)
    eps = [make_ep(20, s) for s in range(3)]
    for e in eps:
        st.append(e)
    z = zarr.open(str(path), mode="r")
    np.testing.assert_array_equal(z["meta/episode_ends"][:], [20, 40, 60])
    assert z["meta/episode_ends"].dtype == np.int64
    np.testing.assert_array_equal(z["data/action"][:], np.concatenate([e.data["action"] for e in eps]))
    np.testing.assert_array_equal(z["data/qpos"][:], np.concatenate([e.data["qpos"] for e in eps]))
    img = z["data/front_rgb"]
    assert img.shape == (60, 96, 128, 3) and img.chunks == (16, 96, 128, 3)
    assert img.compressors, "images should be compressed"
    assert (path / "data" / "front_rgb" / ".zarray").exists(), "zarr format 2 by default (zarr-2 tools)"


# --------------------------------------------------------------------------- crashes
def test_exception_after_data_written_before_commit(tmp_path, monkeypatch):
    path = tmp_path / "s.zarr"
    st = EpisodeStore.create(path)
    before = [make_ep(6, 0), make_ep(4, 1)]
    for e in before:
        st.append(e)
    seen = {}

    def boom(self, manifest):
        seen["frames_on_disk"] = zarr.open(str(path), mode="r")["data/action"].shape[0]
        raise RuntimeError("crash before commit")

    monkeypatch.setattr(EpisodeStore, "_commit", boom)
    with pytest.raises(RuntimeError, match="crash before commit"):
        st.append(make_ep(8, 2))
    assert seen["frames_on_disk"] == 18  # the frames really were written past the end
    monkeypatch.undo()

    assert len(st) == 2
    ro = EpisodeStore.open(path)
    assert len(ro) == 2 and ro.total_frames == 10
    np.testing.assert_array_equal(zarr.open(str(path), mode="r")["meta/episode_ends"][:], [6, 4 + 6])
    assert st.append(make_ep(3, 3)) == 2
    ro.refresh()
    assert len(ro) == 3
    for i, e in enumerate([*before, make_ep(3, 3)]):
        assert_ep_equal(ro.get_episode(i), e)


def test_uncommitted_tail_without_cleanup_is_ignored_then_repaired(tmp_path, monkeypatch):
    path = tmp_path / "s.zarr"
    st = EpisodeStore.create(path)
    st.append(make_ep(5, 0))
    monkeypatch.setattr(EpisodeStore, "_commit", lambda self, m: (_ for _ in ()).throw(KeyboardInterrupt))
    monkeypatch.setattr(EpisodeStore, "_truncate_tail", lambda self: None)  # as if the process died
    with pytest.raises(KeyboardInterrupt):
        st.append(make_ep(50, 1))
    monkeypatch.undo()
    assert zarr.open(str(path), mode="r")["data/front_rgb"].shape[0] == 55

    ro = EpisodeStore.open(path)
    assert len(ro) == 1
    arrays, ends = ro.training_arrays(["action"])
    assert arrays["action"].shape == (5, 23) and list(ends) == [5]

    rw = EpisodeStore.open(path, "a")
    assert rw.last_repair["truncated"]["front_rgb"] == 55
    assert zarr.open(str(path), mode="r")["data/front_rgb"].shape[0] == 5
    rw.append(make_ep(2, 2))
    assert_ep_equal(EpisodeStore.open(path).get_episode(1), make_ep(2, 2))


def test_crash_during_first_append_leaves_no_schema(tmp_path, monkeypatch):
    path = tmp_path / "s.zarr"
    st = EpisodeStore.create(path)
    monkeypatch.setattr(EpisodeStore, "_commit", lambda self, m: (_ for _ in ()).throw(SystemExit))
    monkeypatch.setattr(EpisodeStore, "_truncate_tail", lambda self: None)
    with pytest.raises(SystemExit):
        st.append(make_ep(4, 0))
    monkeypatch.undo()
    assert "front_rgb" in zarr.open(str(path), mode="r")["data"]
    rw = EpisodeStore.open(path, "a")
    assert len(rw) == 0 and rw.keys == [] and "front_rgb" in rw.last_repair["removed_arrays"]
    other = Episode({"obs": np.ones((3, 2), np.float32)}, {"success": True})  # a different key set is fine
    assert rw.append(other) == 0
    assert list(zarr.open(str(path), mode="r")["data"].keys()) == ["obs"]


_CHILD_STALL = """
    import sys, time
    from pathlib import Path
    from benchmark.dataset import EpisodeStore
    from test_dataset import make_ep
    path, ready = sys.argv[1], Path(sys.argv[2])
    orig = EpisodeStore._commit
    def stalled(self, manifest):
        ready.write_text("data written")
        time.sleep(60)
        orig(self, manifest)
    EpisodeStore._commit = stalled
    EpisodeStore.open(path, "a").append(make_ep(40, 99))
"""


def test_sigkill_between_data_and_commit(tmp_path):
    path, ready = tmp_path / "s.zarr", tmp_path / "ready"
    st = EpisodeStore.create(path)
    before = [make_ep(10, 0), make_ep(12, 1, success=False)]
    for e in before:
        st.append(e)
    child = run_child(_CHILD_STALL, str(path), str(ready))
    try:
        wait_for(lambda: ready.exists() or child.poll() is not None)
        assert child.poll() is None, "child exited early"
        assert zarr.open(str(path), mode="r")["data/qpos"].shape[0] == 62  # frames past the end
        with pytest.raises(StoreLockedError, match="locked"):  # the child holds the writer lock
            EpisodeStore.open(path, "a", lock_timeout=0.1)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    assert child.returncode == -signal.SIGKILL

    ro = EpisodeStore.open(path)
    assert len(ro) == 2 and ro.metas() == st.metas()
    rw = EpisodeStore.open(path, "a", lock_timeout=5)  # lock was released by the kernel
    assert rw.last_repair["truncated"]["qpos"] == 62
    assert rw.append(make_ep(3, 5)) == 2
    for i, e in enumerate([*before, make_ep(3, 5)]):
        assert_ep_equal(EpisodeStore.open(path).get_episode(i), e)


_CHILD_LOOP = """
    import sys
    from benchmark.dataset import EpisodeStore
    from test_dataset import make_ep
    st = EpisodeStore.open(sys.argv[1], "a")
    i = len(st)
    while True:
        st.append(make_ep(3 + i % 7, 1000 + i, img=(48, 64)))
        i += 1
"""


@pytest.mark.parametrize("delay", [0.05, 0.23])
def test_sigkill_at_arbitrary_time_keeps_committed_episodes(tmp_path, delay):
    path = tmp_path / "s.zarr"
    EpisodeStore.create(path)
    child = run_child(_CHILD_LOOP, str(path))
    try:
        wait_for(lambda: len(EpisodeStore.open(path)) >= 3 or child.poll() is not None)
        time.sleep(delay)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    assert child.returncode == -signal.SIGKILL
    rw = EpisodeStore.open(path, "a", lock_timeout=5)
    n = len(rw)
    assert n >= 3
    for i in range(n):
        assert_ep_equal(rw.get_episode(i), make_ep(3 + i % 7, 1000 + i, img=(48, 64)))
    assert rw.append(make_ep(3 + n % 7, 1000 + n, img=(48, 64))) == n
    z = zarr.open(str(path), mode="r")
    assert z["meta/episode_ends"].shape == (n + 1,) and z["data/action"].shape[0] == rw.total_frames


_CHILD_WRITER = """
    import sys
    from benchmark.dataset import EpisodeStore
    from test_dataset import make_ep
    st = EpisodeStore.open(sys.argv[1], "a")
    for j in range(5):
        st.append(make_ep(4, int(sys.argv[2]) + j, img=(24, 32)))
"""


def test_two_processes_append_concurrently(tmp_path):
    path = tmp_path / "s.zarr"
    EpisodeStore.create(path)
    kids = [run_child(_CHILD_WRITER, str(path), str(base)) for base in (100, 200)]
    for k in kids:
        assert k.wait(timeout=60) == 0
    st = EpisodeStore.open(path)
    assert len(st) == 10 and st.total_frames == 40
    seeds = sorted(m["seed"] for m in st.metas())
    assert seeds == [*range(100, 105), *range(200, 205)]
    for i, m in enumerate(st.metas()):
        assert_ep_equal(st.get_episode(i), make_ep(4, m["seed"], img=(24, 32)))


def test_lock_held_by_other_writer(tmp_path):
    path = tmp_path / "s.zarr"
    st = EpisodeStore.open(EpisodeStore.create(path).path, "a", lock_timeout=0.1)
    with WriterLock(path, 1.0), pytest.raises(StoreLockedError, match=f"pid {os.getpid()}"):
        st.append(make_ep(2, 0))
    assert len(st) == 0
    st.append(make_ep(2, 0))
    assert len(EpisodeStore.open(path)) == 1


# --------------------------------------------------------------------------- refusals
def test_refuses_foreign_zarr(tmp_path):
    path = tmp_path / "dp.zarr"  # a Diffusion Policy replay buffer, not ours
    g = zarr.open_group(str(path), mode="w", zarr_format=2)
    g.create_group("data").create_array("action", shape=(10, 2), dtype=np.float32)
    g.create_group("meta").create_array("episode_ends", shape=(1,), dtype=np.int64)
    with pytest.raises(StoreError, match="foreign zarr.*Diffusion Policy"):
        EpisodeStore.open(path)
    with pytest.raises(StoreError, match="already exists"):
        EpisodeStore.create(path, exist_ok=False)
    with pytest.raises(StoreError, match="does not exist"):
        EpisodeStore.open(tmp_path / "missing")
    assert isinstance(StoreError("x"), ValueError)


def _edit_manifest(path: Path, fn) -> None:
    mp = path / MANIFEST_NAME
    m = json.loads(mp.read_text())
    fn(m)
    mp.write_text(json.dumps(m))


def test_refuses_newer_format_version(tmp_path):
    path = tmp_path / "s.zarr"
    EpisodeStore.create(path).append(make_ep(3, 0))
    _edit_manifest(path, lambda m: m.update(format_version=99))
    with pytest.raises(StoreError, match="format version 99.*upgrade"):
        EpisodeStore.open(path)
    with pytest.raises(StoreError, match="format version 99"):
        EpisodeStore.open(path, "a")


@pytest.mark.parametrize(
    "corrupt, message",
    [
        (lambda p: (p / MANIFEST_NAME).write_text('{"format": "kinedex-bench/epi'), "not valid JSON"),
        (lambda p: _edit_manifest(p, lambda m: m["episodes"].pop()), "2 episode_ends but 1 episode metas"),
        (lambda p: _edit_manifest(p, lambda m: m.update(episode_ends=[3, 2])), r"episode_ends\[1\]"),
        (lambda p: _edit_manifest(p, lambda m: m.update(format="something-else")), "manifest format"),
        (lambda p: zarr.open(str(p), mode="r+")["data/tactile"].resize((4, 5, 120, 3)), "data/tactile has 4"),
        (lambda p: zarr.open_group(str(p), mode="r+").attrs.pop("kinedex_bench"), "marker"),
    ],
)
def test_refuses_corrupt_store(tmp_path, corrupt, message):
    path = tmp_path / "s.zarr"
    st = EpisodeStore.create(path)
    st.append(make_ep(3, 0))
    st.append(make_ep(3, 1))
    corrupt(path)
    with pytest.raises(StoreError, match=message):
        EpisodeStore.open(path)


def test_refuses_mismatched_episode_naming_the_key(tmp_path):
    path = tmp_path / "s.zarr"
    st = EpisodeStore.create(path)
    st.append(make_ep(3, 0))
    ep = make_ep(3, 1)
    del ep.data["tactile"]
    with pytest.raises(EpisodeError, match=r"missing keys \['tactile'\]"):
        st.append(ep)
    ep = make_ep(3, 1, img=(64, 64))
    with pytest.raises(EpisodeError, match="'front_rgb'.*(64, 64, 3).*(96, 128, 3)"):
        st.append(ep)
    ep = make_ep(3, 1)
    ep.data["action"] = ep.data["action"].astype(np.float64)
    with pytest.raises(EpisodeError, match="'action': dtype float64, store has float32"):
        st.append(ep)
    ep = make_ep(3, 1)
    ep.data["extra_cam"] = ep.data["front_rgb"]
    with pytest.raises(EpisodeError, match="unexpected keys.*extra_cam"):
        st.append(ep)
    ep = make_ep(3, 1)
    ep.data["qvel"] = ep.data["qvel"][:2]
    with pytest.raises(EpisodeError, match="'qvel' has 2 frames"):
        st.append(ep)
    with pytest.raises(EpisodeError, match="failure_reason"):
        st.append(make_ep(3, 1, failure_reason=None, success=False))
    with pytest.raises(EpisodeError, match="success"):
        st.append(Episode(make_ep(3, 1).data, {"task": "pour"}))
    with pytest.raises(EpisodeError, match="not JSON-serialisable"):
        st.append(make_ep(3, 1, operator={"f": object()}))
    assert len(EpisodeStore.open(path)) == 1 and st.total_frames == 3


# --------------------------------------------------------------------------- selection / derivation
def test_success_only_filtering(tmp_path):
    st = EpisodeStore.create(tmp_path / "s.zarr")
    eps = [make_ep(4, 0), make_ep(5, 1, success=False), make_ep(6, 2), make_ep(7, 3, task="stack")]
    for e in eps:
        st.append(e)
    assert len(st) == 4
    assert st.indices() == [0, 2, 3]
    assert st.indices(success_only=False) == [0, 1, 2, 3]
    assert st.indices(where={"task": "stack"}) == [3]
    arrays, ends = st.training_arrays(["action", "front_rgb"])
    assert list(ends) == [4, 10, 17] and ends.dtype == np.int64
    np.testing.assert_array_equal(
        arrays["action"], np.concatenate([eps[i].data["action"] for i in (0, 2, 3)])
    )
    assert arrays["front_rgb"].shape == (17, 96, 128, 3)
    all_arrays, all_ends = st.training_arrays(["qpos"], success_only=False)
    assert list(all_ends) == [4, 9, 15, 22] and all_arrays["qpos"].shape == (22, 30)
    empty, e_ends = st.training_arrays(["qpos"], indices=[])
    assert empty["qpos"].shape == (0, 30) and len(e_ends) == 0

    s = store_summary(st.path)
    assert (s["episodes"], s["successes"], s["failures"]) == (4, 3, 1)
    assert s["failure_reasons"] == {"object_dropped": 1} and s["success_frames"] == 17
    assert s["keys"]["tactile"] == {"shape": [22, 5, 120, 3], "dtype": "float32", "chunks": [128, 5, 120, 3]}
    assert s["by_task"] == {"pour": {"episodes": 3, "successes": 2}, "stack": {"episodes": 1, "successes": 1}}
    json.dumps(s)


def test_copy_to_leaves_input_bit_identical(tmp_path):
    src = tmp_path / "src.zarr"
    st = EpisodeStore.create(src, {"hand": "inspire"})
    eps = [make_ep(5, 0), make_ep(6, 1, success=False), make_ep(4, 2)]
    for e in eps:
        st.append(e)
    before = tree_hash(src)

    def inpaint(ep: Episode) -> Episode | None:
        if ep.meta["seed"] == 2:
            return None  # dropped
        ep.data["front_rgb"][:] = 7  # in-place on the loaded copy must not reach the source
        ep.data["front_rgb_mask"] = np.zeros(ep.data["front_rgb"].shape[:3], dtype=bool)
        return ep

    out = st.copy_to(tmp_path / "out.zarr", transform=inpaint, extra_meta={"inpainter": "telea"})
    assert tree_hash(src) == before
    assert_ep_equal(EpisodeStore.open(src).get_episode(0), eps[0])

    ro = EpisodeStore.open(out.path)
    assert len(ro) == 2 and "front_rgb_mask" in ro.keys
    assert (ro.get_episode(1).data["front_rgb"] == 7).all()
    np.testing.assert_array_equal(ro.get_episode(1).data["tactile"], eps[1].data["tactile"])
    assert ro.episode_meta(1)["failure_reason"] == "object_dropped"
    assert all(m["extra"] == {"inpainter": "telea"} for m in ro.metas())
    assert ro.attrs["hand"] == "inspire" and ro.attrs["extra"] == {"inpainter": "telea"}
    assert ro.attrs["provenance"][0]["source"] == str(src.resolve())
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temp dirs left behind"
    with pytest.raises(StoreError, match="already exists"):
        st.copy_to(tmp_path / "out.zarr")

    def failing(ep):
        raise RuntimeError("segmenter crashed")

    with pytest.raises(RuntimeError, match="segmenter"):
        st.copy_to(tmp_path / "out2.zarr", transform=failing)
    assert not (tmp_path / "out2.zarr").exists()


def test_create_exist_ok(tmp_path):
    path = tmp_path / "s.zarr"
    EpisodeStore.create(path, {"hand": "inspire"}).append(make_ep(2, 0))
    again = EpisodeStore.create(path, {"hand": "inspire"}, exist_ok=True)
    assert len(again) == 1 and again.mode == "a"
    with pytest.raises(StoreError, match=r"different attrs.*hand"):
        EpisodeStore.create(path, {"hand": "allegro"}, exist_ok=True)
    empty_dir = tmp_path / "empty"
    empty_dir.mkdir()
    assert len(EpisodeStore.create(empty_dir)) == 0
