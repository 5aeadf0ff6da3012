"""On-disk format of the episode store: manifest, validation, atomic writes, writer lock.

The manifest (``kinedex_manifest.json`` at the store root) is the single source of truth for
what is committed. It is only ever replaced atomically (write a temp file, fsync, ``os.replace``,
fsync the directory), so a reader sees either the old or the new commit, never a mix.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import json
import math
import os
import time
import uuid
from pathlib import Path
from typing import Any

import numpy as np

from benchmark.provenance import package_version, provenance

FORMAT_NAME = "kinedex-bench/episode-store"
FORMAT_VERSION = 1
MANIFEST_NAME = "kinedex_manifest.json"
LOCK_NAME = ".kinedex.lock"
ROOT_ATTR = "kinedex_bench"  # key of our marker in the zarr root attributes


class StoreError(ValueError):
    """The path is not a usable episode store (foreign, wrong version, corrupt, locked, read-only...)."""


class StoreLockedError(StoreError):
    """Another process holds the writer lock for longer than the allowed wait."""


def utc_now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")




# --------------------------------------------------------------------------- JSON normalisation
def to_jsonable(obj: Any, where: str = "meta") -> Any:
    """Return a JSON-serialisable copy of ``obj`` (numpy scalars/arrays, tuples, Paths converted).

    Raises TypeError naming the offending entry (``where``) for anything else.
    """
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, int | float):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist(), where)
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise TypeError(f"{where}: key {k!r} is not a string (metadata must be JSON-serialisable)")
            out[k] = to_jsonable(v, f"{where}[{k!r}]")
        return out
    if isinstance(obj, list | tuple):
        return [to_jsonable(v, f"{where}[{i}]") for i, v in enumerate(obj)]
    raise TypeError(f"{where}: value of type {type(obj).__name__} is not JSON-serialisable")


# --------------------------------------------------------------------------- manifest
def new_manifest(attrs: dict, zarr_format: int, chunk_frames: dict[str, int]) -> dict:
    return {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "zarr_format": zarr_format,
        "created_at": utc_now(),
        "created_by": {"package": "kinedex-bench", "version": package_version(), **provenance()},
        "attrs": attrs,
        "chunk_frames": chunk_frames,
        "schema": None,  # {key: {"shape": [per-frame dims], "dtype": "<f4", "chunks": int}} after 1st episode
        "generation": 0,
        "episode_ends": [],
        "episodes": [],
    }


def write_manifest(root: Path, manifest: dict) -> None:
    """Atomically replace the manifest (the commit point of every mutation)."""
    text = json.dumps(manifest, separators=(",", ":"))
    tmp = root / f".{MANIFEST_NAME}.{uuid.uuid4().hex}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, root / MANIFEST_NAME)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    fsync_dir(root)


def fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        dfd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)


def _looks_like_zarr(root: Path) -> bool:
    return (root / ".zgroup").exists() or (root / "zarr.json").exists()


def read_manifest(root: Path) -> dict:
    """Read and validate the manifest of the store at ``root``; raise StoreError saying what is wrong."""
    if not root.exists():
        raise StoreError(f"no episode store at {root}: path does not exist")
    if not root.is_dir():
        raise StoreError(f"no episode store at {root}: not a directory")
    mpath = root / MANIFEST_NAME
    if not mpath.exists():
        if _looks_like_zarr(root):
            hint = ""
            if (root / "data").is_dir() and (root / "meta").is_dir():
                hint = " (it has data/ and meta/ groups: probably a Diffusion Policy replay buffer"
                hint += " not written by kinedex-bench; import it with EpisodeStore.create + append)"
            raise StoreError(
                f"foreign zarr store at {root}: no {MANIFEST_NAME}, not a kinedex-bench episode store{hint}"
            )
        raise StoreError(f"not an episode store at {root}: no {MANIFEST_NAME}")
    try:
        text = mpath.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise StoreError(f"corrupt episode store at {root}: cannot read {MANIFEST_NAME}: {e}") from e
    try:
        m = json.loads(text)
    except json.JSONDecodeError as e:
        raise StoreError(f"corrupt episode store at {root}: {MANIFEST_NAME} is not valid JSON ({e})") from e
    validate_manifest(m, root)
    return m


def validate_manifest(m: Any, root: Path | str) -> None:
    def bad(msg: str) -> StoreError:
        return StoreError(f"corrupt episode store at {root}: {MANIFEST_NAME}: {msg}")

    if not isinstance(m, dict):
        raise bad("top level is not an object")
    if m.get("format") != FORMAT_NAME:
        raise StoreError(
            f"not a kinedex-bench episode store at {root}: manifest format is {m.get('format')!r}, "
            f"expected {FORMAT_NAME!r}"
        )
    v = m.get("format_version")
    if not isinstance(v, int) or isinstance(v, bool):
        raise bad(f"format_version is {v!r}, expected an integer")
    if v > FORMAT_VERSION:
        raise StoreError(
            f"episode store at {root} was written with format version {v} (by kinedex-bench "
            f"{(m.get('created_by') or {}).get('version', '?')}); this kinedex-bench "
            f"{package_version()} reads format version {FORMAT_VERSION}: upgrade kinedex-bench"
        )
    if v < FORMAT_VERSION:
        raise StoreError(
            f"episode store at {root} has old format version {v}; this kinedex-bench reads only "
            f"version {FORMAT_VERSION} and has no migration for it"
        )
    for field, typ in (("attrs", dict), ("episode_ends", list), ("episodes", list), ("chunk_frames", dict)):
        if not isinstance(m.get(field), typ):
            raise bad(f"field {field!r} missing or not a {typ.__name__}")
    if m.get("zarr_format") not in (2, 3):
        raise bad(f"zarr_format is {m.get('zarr_format')!r}, expected 2 or 3")
    ends, eps = m["episode_ends"], m["episodes"]
    if len(ends) != len(eps):
        raise bad(f"{len(ends)} episode_ends but {len(eps)} episode metas")
    prev = 0
    for i, e in enumerate(ends):
        if not isinstance(e, int) or isinstance(e, bool) or e <= prev:
            raise bad(f"episode_ends[{i}] = {e!r} is not an integer > previous end {prev}")
        prev = e
    for i, meta in enumerate(eps):
        if not isinstance(meta, dict) or not isinstance(meta.get("success"), bool):
            raise bad(f"episode {i} meta is not an object with a boolean 'success'")
    schema = m.get("schema")
    if schema is None:
        if ends:
            raise bad("episodes are committed but there is no schema")
        return
    if not isinstance(schema, dict) or not schema:
        raise bad("schema is not a non-empty object")
    for k, s in schema.items():
        ok = (
            isinstance(s, dict)
            and isinstance(s.get("shape"), list)
            and all(isinstance(d, int) and d >= 0 for d in s["shape"])
            and isinstance(s.get("dtype"), str)
            and isinstance(s.get("chunks"), int)
            and s["chunks"] > 0
        )
        if not ok:
            raise bad(f"schema entry for {k!r} is malformed: {s!r}")
        try:
            np.dtype(s["dtype"])
        except TypeError as e:
            raise bad(f"schema entry for {k!r} has unknown dtype {s['dtype']!r}") from e


# --------------------------------------------------------------------------- schema helpers
def frame_spec(arr: np.ndarray) -> tuple[tuple[int, ...], np.dtype]:
    return tuple(int(d) for d in arr.shape[1:]), arr.dtype


def default_chunk_frames(frame_shape: tuple[int, ...], dtype: np.dtype, target_bytes: int = 1 << 20) -> int:
    """Frames per chunk: ~1 MiB chunks, a power of two in [16, 4096] (images -> 16 frames)."""
    frame_bytes = max(1, int(np.prod(frame_shape, dtype=np.int64)) * np.dtype(dtype).itemsize)
    n = max(1, target_bytes // frame_bytes)
    n = 1 << int(math.floor(math.log2(n)))
    return int(min(4096, max(16, n)))


# --------------------------------------------------------------------------- lock
class WriterLock:
    """Exclusive ``fcntl.flock`` on ``<store>/.kinedex.lock``; released automatically if the process dies.

    Waits up to ``timeout`` seconds, then raises StoreLockedError naming the holder's pid.
    """

    def __init__(self, root: Path, timeout: float):
        self.path = root / LOCK_NAME
        self.timeout = timeout
        self._fd: int | None = None

    def __enter__(self) -> WriterLock:
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise StoreError(f"cannot take the writer lock of {self.path.parent}: {e}") from e
        deadline = time.monotonic() + self.timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    try:
                        holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
                    finally:
                        os.close(fd)
                    raise StoreLockedError(
                        f"episode store {self.path.parent} is locked by another writer (pid {holder}); "
                        f"waited {self.timeout:g} s"
                    ) from None
                time.sleep(0.02)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        return self

    def __exit__(self, *exc) -> None:
        fd, self._fd = self._fd, None
        if fd is not None:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
