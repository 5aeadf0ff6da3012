"""kinedex-bench perf [--only a,b] [--json]"""

from __future__ import annotations

import json
import sys

from ._common import add_json_flag, emit_json

HELP = "measure performance figures as ratios against the raw simulator and peers measured in the same run"


def add_arguments(p) -> None:
    p.add_argument("--only", help="comma-separated probe names (default: all)")
    p.add_argument("--out", help="also write the figures to this JSON file")
    add_json_flag(p)


def _flatten(prefix: str, obj, rows: list) -> None:
    if isinstance(obj, dict):
        for k, v in obj.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, rows)
    else:
        rows.append((prefix, obj))


def run(args) -> int:
    import os

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from benchmark.app.perf import run_probes

    res = run_probes(args.only.split(",") if args.only else None, log=lambda m: print(m, file=sys.stderr))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(res, f, indent=2, default=str)
    if args.json:
        emit_json(res)
        return 0
    rows: list = []
    _flatten("", res, rows)
    for k, v in rows:
        if k.endswith("_probe_s"):
            continue
        print(f"{k:60s} {v:.4g}" if isinstance(v, float) else f"{k:60s} {v}")
    return 0
