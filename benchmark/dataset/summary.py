"""``store_summary``: what ``kinedex-bench dataset info`` prints."""

from __future__ import annotations

import os
from collections import Counter
from pathlib import Path

from .store import EpisodeStore


def _disk_bytes(root: Path) -> int:
    total = 0
    for dirpath, _, files in os.walk(root):
        for f in files:
            try:
                total += os.path.getsize(os.path.join(dirpath, f))
            except OSError:
                pass
    return total


def store_summary(path: str | os.PathLike) -> dict:
    """Summarise the store at ``path`` (opened read-only; StoreError if it is not a valid store).

    Returns a JSON-serialisable dict: ``path, format_version, zarr_format, attrs, episodes,
    successes, failures, failure_reasons {reason: n}, frames, success_frames,
    by_task {task: {episodes, successes}}, by_collector {...}, keys {key: {shape, dtype, chunks}}``
    (``shape`` includes the total frame count first) and ``disk_bytes``.
    """
    st = EpisodeStore.open(path, "r")
    metas = st.metas()
    lengths = st.episode_lengths()
    succ = [m["success"] for m in metas]

    def group(field: str) -> dict:
        out: dict = {}
        for m in metas:
            d = out.setdefault(str(m.get(field)), {"episodes": 0, "successes": 0})
            d["episodes"] += 1
            d["successes"] += int(m["success"])
        return out

    keys = {}
    for k, s in st._manifest["schema"].items() if st._manifest["schema"] else ():
        shape, dtype = st.schema[k]
        keys[k] = {"shape": [st.total_frames, *shape], "dtype": str(dtype), "chunks": [s["chunks"], *shape]}
    return {
        "path": str(Path(path)),
        "format_version": st._manifest["format_version"],
        "zarr_format": st.zarr_format,
        "attrs": st.attrs,
        "episodes": len(st),
        "successes": int(sum(succ)),
        "failures": len(st) - int(sum(succ)),
        "failure_reasons": dict(Counter(m["failure_reason"] for m in metas if not m["success"])),
        "frames": st.total_frames,
        "success_frames": int(sum(n for n, ok in zip(lengths, succ) if ok)),
        "by_task": group("task"),
        "by_collector": group("collector"),
        "keys": keys,
        "disk_bytes": _disk_bytes(st.path),
    }
