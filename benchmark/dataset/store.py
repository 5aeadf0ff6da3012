"""EpisodeStore: an append-only, crash-safe zarr store of demonstration episodes.

Layout (Diffusion Policy replay-buffer compatible, zarr format 2 by default so zarr-2 tools read it)::

    <store>/
      data/<key>            (N_frames, *frame_shape) arrays, all episodes concatenated over time
      meta/episode_ends     (N_episodes,) int64 cumulative ends (mirror of the manifest)
      kinedex_manifest.json commit record: format version, store attrs, schema, episode_ends, metas
      .kinedex.lock         writer lock (fcntl.flock)

Only the manifest says what is committed. Frames beyond its last end are an unfinished append
(ignored by readers, truncated by ``open(mode="a")`` and overwritten by the next append).
"""

from __future__ import annotations

import contextlib
import copy
import os
import shutil
import threading
import uuid
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from ._format import (
    FORMAT_NAME,
    FORMAT_VERSION,
    LOCK_NAME,
    MANIFEST_NAME,
    ROOT_ATTR,
    StoreError,
    WriterLock,
    default_chunk_frames,
    new_manifest,
    package_version,
    provenance,
    read_manifest,
    to_jsonable,
    utc_now,
    write_manifest,
)

#: Per-episode metadata fields filled with these defaults when absent (``success`` is required).
META_DEFAULTS: dict[str, Any] = {
    "task": None,
    "collector": None,  # e.g. "kinesthetic", "vr_teleop"
    "hand": None,
    "seed": None,
    "failure_reason": None,  # required (non-empty str) when success is False
    "duration_s": None,
    "operator": {},  # operator-model parameters
    "model_fingerprint": None,
    "collector_info": {},
    "extra": {},  # free-form, e.g. {"segmenter": ..., "inpainter": ...}
}


class EpisodeError(StoreError):
    """An episode cannot be appended: bad arrays, bad meta, or keys/shapes/dtypes differing from the store."""


@dataclass
class Episode:
    """One demonstration (or failed attempt).

    data: ``{key: array}``, every array of shape ``(T, *frame_shape)`` with the same ``T >= 1``, e.g.
        ``front_rgb`` (T,96,128,3) uint8, ``tactile`` (T,5,120,3) float32, ``action`` (T,23),
        ``qpos`` (T,nq) float64, ``qvel`` (T,nv) float64, ``time`` (T,).
    meta: JSON-serialisable dict; ``success`` (bool) is required, ``failure_reason`` (str) when it is
        False; see ``META_DEFAULTS`` for the other standard fields (``version`` and ``recorded_at``
        are filled in by ``append``).
    """

    data: dict[str, np.ndarray]
    meta: dict = field(default_factory=dict)

    @property
    def length(self) -> int:
        """Number of frames T (0 for an empty episode)."""
        return int(next(iter(self.data.values())).shape[0]) if self.data else 0


def _check_key(k: Any) -> None:
    if not isinstance(k, str) or not k or "/" in k or k.startswith(".") or k != k.strip():
        raise EpisodeError(f"invalid data key {k!r}: must be a non-empty name without '/' or leading '.'")


def _prepare_data(data: dict) -> dict[str, np.ndarray]:
    if not isinstance(data, dict) or not data:
        raise EpisodeError("episode has no data arrays")
    out: dict[str, np.ndarray] = {}
    T = None
    for k, v in data.items():
        _check_key(k)
        a = np.ascontiguousarray(v)
        if a.ndim < 1:
            raise EpisodeError(f"data key {k!r} is a scalar; every array needs a leading time axis")
        if a.dtype.kind not in "biuf":
            raise EpisodeError(f"data key {k!r} has unsupported dtype {a.dtype} (need bool/int/float)")
        if T is None:
            T = a.shape[0]
        elif a.shape[0] != T:
            raise EpisodeError(f"data key {k!r} has {a.shape[0]} frames but other keys have {T}")
        out[k] = a
    if T == 0:
        raise EpisodeError("episode has 0 frames")
    return out


def _prepare_meta(meta: dict) -> dict:
    try:
        m = to_jsonable(dict(meta or {}), "meta")
    except TypeError as e:
        raise EpisodeError(str(e)) from e
    if not isinstance(m.get("success"), bool):
        raise EpisodeError(f"meta['success'] must be a bool, got {m.get('success')!r}")
    if not m["success"] and not (isinstance(m.get("failure_reason"), str) and m["failure_reason"]):
        raise EpisodeError("a failed episode (success=False) needs a non-empty meta['failure_reason']")
    for k, v in META_DEFAULTS.items():
        m.setdefault(k, copy.deepcopy(v))
    m.setdefault("version", package_version())
    m.setdefault("provenance", provenance())    # versions of mujoco, pin, placo, torch, numpy + git commit
    m.setdefault("recorded_at", utc_now())
    return m


def _schema_mismatch(data: dict[str, np.ndarray], schema: dict) -> str | None:
    problems = []
    missing = [k for k in schema if k not in data]
    extra = [k for k in data if k not in schema]
    if missing:
        problems.append(f"missing keys {missing}")
    if extra:
        problems.append(f"unexpected keys {extra}")
    for k, s in schema.items():
        if k not in data:
            continue
        a = data[k]
        if list(a.shape[1:]) != s["shape"]:
            problems.append(f"key {k!r}: per-frame shape {tuple(a.shape[1:])}, store has {tuple(s['shape'])}")
        if a.dtype != np.dtype(s["dtype"]):
            problems.append(f"key {k!r}: dtype {a.dtype}, store has {np.dtype(s['dtype'])}")
    return "; ".join(problems) or None


class EpisodeStore:
    """Append-only episode store; see the module docstring for the layout and guarantees.

    Open with ``EpisodeStore.create(path, attrs)`` or ``EpisodeStore.open(path, mode)``. Several
    processes may append to one store: each append takes the writer lock and re-reads the manifest.
    """

    def __init__(self, path: Path, mode: str, manifest: dict, lock_timeout: float):
        self.path = path
        self.mode = mode
        self.lock_timeout = lock_timeout
        self._manifest = manifest
        self._tlock = threading.Lock()
        self.last_repair: dict = {}
        zmode = "r+" if mode == "a" else "r"
        try:
            self._root = zarr.open_group(
                store=str(path), mode=zmode, zarr_format=manifest["zarr_format"], use_consolidated=False
            )
        except Exception as e:
            raise StoreError(f"corrupt episode store at {path}: zarr root unreadable: {e}") from e
        self._check_zarr()

    # ------------------------------------------------------------------ construction
    @classmethod
    def create(
        cls,
        path: str | os.PathLike,
        attrs: dict | None = None,
        exist_ok: bool = False,
        *,
        zarr_format: int = 2,
        chunk_frames: dict[str, int] | None = None,
        lock_timeout: float = 60.0,
    ) -> EpisodeStore:
        """Create an empty store (atomically: built in a sibling temp dir, then renamed) opened with mode "a".

        attrs: store-level JSON attrs (hand, cameras, image shape, fps, ...).
        exist_ok: if a store already exists at ``path``, open it ("a") instead; its attrs must equal
            ``attrs`` when given. zarr_format: 2 (Diffusion Policy / zarr-2 compatible) or 3.
        chunk_frames: frames per chunk for given keys (default ~1 MiB chunks, 16 frames for images).
        """
        root = Path(path)
        try:
            attrs_j = to_jsonable(dict(attrs or {}), "attrs")
            chunks_j = {str(k): int(v) for k, v in (chunk_frames or {}).items()}
        except TypeError as e:
            raise StoreError(str(e)) from e
        if zarr_format not in (2, 3):
            raise StoreError(f"zarr_format must be 2 or 3, got {zarr_format!r}")
        if any(v <= 0 for v in chunks_j.values()):
            raise StoreError(f"chunk_frames must be positive: {chunks_j}")

        def existing() -> EpisodeStore:
            st = cls.open(root, "a", lock_timeout=lock_timeout)
            if attrs is not None and st.attrs != attrs_j:
                diff = sorted(k for k in set(st.attrs) | set(attrs_j) if st.attrs.get(k) != attrs_j.get(k))
                raise StoreError(f"episode store at {root} exists with different attrs (differ in {diff})")
            return st

        if root.exists() and not (root.is_dir() and not any(root.iterdir())):
            if exist_ok:
                return existing()
            raise StoreError(f"{root} already exists (pass exist_ok=True to open an existing store)")
        root.parent.mkdir(parents=True, exist_ok=True)
        tmp = root.parent / f".{root.name}.{uuid.uuid4().hex[:12]}.creating"
        try:
            g = zarr.open_group(store=str(tmp), mode="w", zarr_format=zarr_format)
            g.attrs[ROOT_ATTR] = {
                "format": FORMAT_NAME,
                "format_version": FORMAT_VERSION,
                "manifest": MANIFEST_NAME,
                "attrs": attrs_j,
            }
            g.create_group("data")
            meta = g.create_group("meta")
            meta.create_array("episode_ends", shape=(0,), chunks=(4096,), dtype=np.int64)
            write_manifest(tmp, new_manifest(attrs_j, zarr_format, chunks_j))
            try:
                os.rename(tmp, root)  # replaces an empty dir, fails on a non-empty one
            except OSError:
                if exist_ok and (root / MANIFEST_NAME).exists():
                    return existing()  # lost a creation race
                raise StoreError(f"{root} already exists") from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return cls.open(root, "a", lock_timeout=lock_timeout)

    @classmethod
    def open(cls, path: str | os.PathLike, mode: str = "r", *, lock_timeout: float = 60.0) -> EpisodeStore:
        """Open an existing store. mode "r": read only; "a": read + append.

        Validates format name and version, manifest consistency and the zarr arrays (StoreError
        saying what is wrong). With "a", under the writer lock, repairs the leftovers of an
        interrupted append: truncates data arrays to the committed end, drops arrays not in the
        schema, rewrites ``meta/episode_ends``, removes temp files (reported in ``last_repair``).
        """
        if mode not in ("r", "a"):
            raise ValueError(f"mode must be 'r' or 'a', got {mode!r}")
        root = Path(path)
        st = cls(root, mode, read_manifest(root), lock_timeout)
        if mode == "a":
            with st._tlock, WriterLock(root, lock_timeout):
                st._manifest = read_manifest(root)
                st._check_zarr()
                st.last_repair = st._repair()
        return st

    def refresh(self) -> None:
        """Re-read the manifest (see episodes committed by other processes since opening)."""
        with self._tlock:
            self._manifest = read_manifest(self.path)
            self._check_zarr()

    def __enter__(self) -> EpisodeStore:
        return self

    def __exit__(self, *exc) -> None:
        pass

    def __repr__(self) -> str:
        return f"EpisodeStore({str(self.path)!r}, mode={self.mode!r}, episodes={len(self)})"

    # ------------------------------------------------------------------ validation / repair
    def _data_group(self):
        try:
            return self._root["data"]
        except KeyError:
            raise StoreError(f"corrupt episode store at {self.path}: no data/ group") from None

    def _array(self, key: str):
        try:
            return self._data_group()[key]
        except KeyError:
            raise StoreError(f"corrupt episode store at {self.path}: array data/{key} is missing") from None
        except Exception as e:
            raise StoreError(f"corrupt episode store at {self.path}: data/{key} unreadable: {e}") from e

    def _check_zarr(self) -> None:
        m = self._manifest
        marker = self._root.attrs.get(ROOT_ATTR)
        if not isinstance(marker, dict) or marker.get("format") != FORMAT_NAME:
            raise StoreError(
                f"corrupt episode store at {self.path}: zarr root attrs lack the {ROOT_ATTR} marker"
            )
        if marker.get("format_version") != m["format_version"]:
            raise StoreError(
                f"corrupt episode store at {self.path}: zarr attrs say format version "
                f"{marker.get('format_version')!r}, manifest says {m['format_version']}"
            )
        end = m["episode_ends"][-1] if m["episode_ends"] else 0
        for k, s in (m["schema"] or {}).items():
            a = self._array(k)
            if not isinstance(a, zarr.Array):
                raise StoreError(f"corrupt episode store at {self.path}: data/{k} is not an array")
            if list(a.shape[1:]) != s["shape"] or a.dtype != np.dtype(s["dtype"]):
                raise StoreError(
                    f"corrupt episode store at {self.path}: data/{k} is {a.shape[1:]} {a.dtype}, "
                    f"manifest schema says {tuple(s['shape'])} {np.dtype(s['dtype'])}"
                )
            if a.shape[0] < end:
                raise StoreError(
                    f"corrupt episode store at {self.path}: data/{k} has {a.shape[0]} frames but "
                    f"the manifest commits {end}"
                )

    def _repair(self) -> dict:
        """Undo an interrupted append (caller holds the writer lock). Returns what was changed."""
        m = self._manifest
        schema = m["schema"] or {}
        end = self.total_frames
        rep: dict = {
            "truncated": {},
            "removed_arrays": [],
            "removed_files": 0,
            "episode_ends_rewritten": False,
        }
        dg = self._data_group()
        for name in list(dg.keys()):
            if name not in schema:
                del dg[name]
                rep["removed_arrays"].append(name)
        for k in schema:
            a = self._array(k)
            if a.shape[0] != end:
                rep["truncated"][k] = int(a.shape[0])
                a.resize((end, *a.shape[1:]))
        rep["episode_ends_rewritten"] = self._sync_episode_ends(force=False)
        for dirpath, _, files in os.walk(self.path):
            for f in files:
                if f.endswith(".partial") or (f.startswith(f".{MANIFEST_NAME}.") and f.endswith(".tmp")):
                    with contextlib.suppress(OSError):
                        os.unlink(os.path.join(dirpath, f))
                        rep["removed_files"] += 1
        return {k: v for k, v in rep.items() if v}

    def _sync_episode_ends(self, force: bool = True) -> bool:
        """Make ``meta/episode_ends`` equal the manifest's; returns True if it was rewritten."""
        ends = np.asarray(self._manifest["episode_ends"], dtype=np.int64)
        mg = self._root.require_group("meta")
        if "episode_ends" in mg:
            ea = mg["episode_ends"]
            if not force and ea.shape == ends.shape and np.array_equal(ea[:], ends):
                return False
        else:
            ea = mg.create_array("episode_ends", shape=(0,), chunks=(4096,), dtype=np.int64)
        ea.resize(ends.shape)
        if len(ends):
            ea[:] = ends
        return True

    def _truncate_tail(self) -> None:
        """Best-effort cleanup after a failed append (caller holds the lock)."""
        committed = read_manifest(self.path)  # from disk: never trust memory about what was committed
        end = committed["episode_ends"][-1] if committed["episode_ends"] else 0
        dg = self._data_group()
        for k in list(dg.keys()):
            if committed["schema"] is None or k not in committed["schema"]:
                del dg[k]
            else:
                a = dg[k]
                if a.shape[0] != end:
                    a.resize((end, *a.shape[1:]))

    # ------------------------------------------------------------------ writing
    def append(self, ep: Episode) -> int:
        """Append one episode atomically and return its index.

        The first episode fixes the store's schema (keys, per-frame shapes, dtypes); later episodes
        must match it exactly (EpisodeError naming the differing keys). Waits up to
        ``lock_timeout`` s for another writer (StoreLockedError after).
        """
        if self.mode != "a":
            raise StoreError(f"episode store at {self.path} is opened read-only (mode 'r')")
        data = _prepare_data(ep.data)
        meta = _prepare_meta(ep.meta)
        T = next(iter(data.values())).shape[0]
        with self._tlock, WriterLock(self.path, self.lock_timeout):
            m = read_manifest(self.path)  # another process may have appended since we looked
            self._manifest = m
            first = m["schema"] is None
            if first:
                schema = {
                    k: {
                        "shape": list(a.shape[1:]),
                        "dtype": a.dtype.str,
                        "chunks": int(m["chunk_frames"].get(k) or default_chunk_frames(a.shape[1:], a.dtype)),
                    }
                    for k, a in data.items()
                }
            else:
                schema = m["schema"]
                problem = _schema_mismatch(data, schema)
                if problem:
                    raise EpisodeError(f"episode does not match store {self.path}: {problem}")
            start = m["episode_ends"][-1] if m["episode_ends"] else 0
            new = dict(m)
            new.update(
                schema=schema,
                generation=m["generation"] + 1,
                episode_ends=[*m["episode_ends"], start + T],
                episodes=[*m["episodes"], meta],
            )
            try:
                self._write_frames(data, schema, start, first)
                self._commit(new)
            except BaseException:
                with contextlib.suppress(Exception):
                    self._truncate_tail()
                raise
            try:
                self._sync_episode_ends()
            except Exception as e:  # committed anyway; the next open("a") rewrites the mirror
                warnings.warn(f"episode committed but meta/episode_ends not updated: {e}", stacklevel=2)
            return len(new["episode_ends"]) - 1

    def _write_frames(self, data: dict[str, np.ndarray], schema: dict, start: int, first: bool) -> None:
        """Write frames at ``[start, start+T)`` past the committed end (invisible until the commit)."""
        dg = self._data_group()
        if first:
            for name in list(dg.keys()):
                del dg[name]
            for k, s in schema.items():
                shape = tuple(s["shape"])
                dg.create_array(
                    k, shape=(0, *shape), chunks=(s["chunks"], *(max(1, d) for d in shape)), dtype=s["dtype"]
                )
        for k, a in data.items():
            za = dg[k]
            za.resize((start + a.shape[0], *a.shape[1:]))
            za[start : start + a.shape[0]] = a

    def _commit(self, manifest: dict) -> None:
        """The commit point: atomically replace the manifest."""
        write_manifest(self.path, manifest)
        self._manifest = manifest

    # ------------------------------------------------------------------ reading
    @property
    def attrs(self) -> dict:
        """Store-level attrs given at creation (a copy)."""
        return copy.deepcopy(self._manifest["attrs"])

    @property
    def keys(self) -> list[str]:
        """Data keys (empty before the first episode)."""
        return list(self._manifest["schema"] or {})

    @property
    def schema(self) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
        """``{key: (frame_shape, dtype)}``."""
        return {
            k: (tuple(s["shape"]), np.dtype(s["dtype"])) for k, s in (self._manifest["schema"] or {}).items()
        }

    @property
    def zarr_format(self) -> int:
        return int(self._manifest["zarr_format"])

    @property
    def total_frames(self) -> int:
        ends = self._manifest["episode_ends"]
        return int(ends[-1]) if ends else 0

    @property
    def episode_ends(self) -> np.ndarray:
        """(N,) int64 cumulative ends of all committed episodes."""
        return np.asarray(self._manifest["episode_ends"], dtype=np.int64)

    def __len__(self) -> int:
        return len(self._manifest["episode_ends"])

    def _index(self, i: int) -> int:
        n = len(self)
        j = int(i) + n if int(i) < 0 else int(i)
        if not 0 <= j < n:
            raise IndexError(f"episode index {i} out of range for a store of {n} episodes")
        return j

    def episode_slice(self, i: int) -> tuple[int, int]:
        """Frame range ``[start, end)`` of episode i in the concatenated arrays."""
        j = self._index(i)
        ends = self._manifest["episode_ends"]
        return (ends[j - 1] if j else 0), ends[j]

    def episode_lengths(self) -> np.ndarray:
        return np.diff(self.episode_ends, prepend=0)

    def episode_meta(self, i: int) -> dict:
        return copy.deepcopy(self._manifest["episodes"][self._index(i)])

    def metas(self) -> list[dict]:
        return copy.deepcopy(self._manifest["episodes"])

    def _keys(self, keys: Sequence[str] | None) -> list[str]:
        if keys is None:
            return self.keys
        if isinstance(keys, str):
            keys = [keys]
        unknown = [k for k in keys if k not in (self._manifest["schema"] or {})]
        if unknown:
            raise KeyError(f"unknown data keys {unknown}; store has {self.keys}")
        return list(keys)

    def get_episode(self, i: int, keys: Sequence[str] | None = None) -> Episode:
        """Load episode i (negative allowed): arrays ``(T, *frame_shape)`` for ``keys`` (default all)."""
        s, e = self.episode_slice(i)
        data = {k: self._array(k)[s:e] for k in self._keys(keys)}
        return Episode(data=data, meta=self.episode_meta(i))

    def indices(self, success_only: bool = True, where: dict | None = None) -> list[int]:
        """Episode indices, successful ones only by default; ``where`` filters by meta equality."""
        out = []
        for i, m in enumerate(self._manifest["episodes"]):
            if success_only and not m["success"]:
                continue
            if where and any(m.get(k) != v for k, v in where.items()):
                continue
            out.append(i)
        return out

    def episodes(self, success_only: bool = False, keys: Sequence[str] | None = None) -> Iterator[Episode]:
        for i in self.indices(success_only):
            yield self.get_episode(i, keys)

    def training_arrays(
        self,
        keys: Sequence[str] | None = None,
        success_only: bool = True,
        indices: Sequence[int] | None = None,
    ) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Replay-buffer view of the selected episodes (default: the successful ones, in order).

        Returns ``({key: (N_sel_frames, *frame_shape)}, episode_ends (E,) int64)`` with the same
        meaning as Diffusion Policy's ``data/*`` and ``meta/episode_ends``.
        """
        ks = self._keys(keys)
        sel = self.indices(success_only) if indices is None else [self._index(i) for i in indices]
        runs: list[list[int]] = []  # contiguous frame ranges, merged to read fewer, larger slices
        for i in sel:
            s, e = self.episode_slice(i)
            if runs and runs[-1][1] == s:
                runs[-1][1] = e
            else:
                runs.append([s, e])
        out = {}
        for k in ks:
            za = self._array(k)
            parts = [za[s:e] for s, e in runs]
            shape, dtype = self.schema[k]
            out[k] = np.concatenate(parts) if parts else np.zeros((0, *shape), dtype=dtype)
        lengths = [self.episode_slice(i)[1] - self.episode_slice(i)[0] for i in sel]
        return out, np.cumsum(np.asarray(lengths, dtype=np.int64), dtype=np.int64)

    # ------------------------------------------------------------------ derivation
    def copy_to(
        self,
        path: str | os.PathLike,
        transform: Callable[[Episode], Episode | None] | None = None,
        extra_meta: dict | None = None,
        *,
        indices: Sequence[int] | None = None,
    ) -> EpisodeStore:
        """Write a new store at ``path`` from this one (which is only read), returned opened "a".

        transform(ep) -> ep (or None to drop it) is applied to each episode (default: all episodes,
        failed ones included); its output may change keys/shapes but must be consistent. extra_meta
        (e.g. ``{"segmenter": "sam2", "inpainter": "propainter"}``) is merged into the new store's
        ``attrs["extra"]`` and every episode's ``meta["extra"]``; ``attrs["provenance"]`` gets an entry.
        All or nothing: built in a temp dir next to ``path``, renamed at the end.
        """
        dst = Path(path)
        if dst.resolve() == self.path.resolve():
            raise StoreError("copy_to destination is the source store")
        if dst.exists() and not (dst.is_dir() and not any(dst.iterdir())):
            raise StoreError(f"copy_to destination {dst} already exists")
        try:
            extra = to_jsonable(dict(extra_meta or {}), "extra_meta")
        except TypeError as e:
            raise StoreError(str(e)) from e
        attrs = self.attrs
        attrs["extra"] = {**attrs.get("extra", {}), **extra}
        attrs["provenance"] = [
            *attrs.get("provenance", []),
            {
                "source": str(self.path.resolve()),
                "source_episodes": len(self),
                "transform": getattr(transform, "__qualname__", repr(transform)) if transform else None,
                "extra": extra,
                "created_at": utc_now(),
            },
        ]
        tmp = dst.parent / f".{dst.name}.{uuid.uuid4().hex[:12]}.copying"
        try:
            out = EpisodeStore.create(
                tmp, attrs, zarr_format=self.zarr_format, chunk_frames=self._manifest["chunk_frames"]
            )
            sel = range(len(self)) if indices is None else [self._index(i) for i in indices]
            for i in sel:
                ep = self.get_episode(i)
                if transform is not None:
                    ep = transform(ep)
                    if ep is None:
                        continue
                meta = dict(ep.meta)
                meta["extra"] = {**(meta.get("extra") or {}), **extra}
                out.append(Episode(ep.data, meta))
            os.rename(tmp, dst)
        except OSError as e:
            raise StoreError(f"copy_to {dst} failed: {e}") from e
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return EpisodeStore.open(dst, "a", lock_timeout=self.lock_timeout)


__all__ = ["Episode", "EpisodeError", "EpisodeStore", "META_DEFAULTS", "LOCK_NAME"]
