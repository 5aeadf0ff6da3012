"""kinedex-bench bench --profile P [--out DIR] [--workers N]

Until the full pipeline (collect -> preprocess -> train -> eval -> report) lands, this runs what
exists — the privileged oracle on every registered task and hand — and says so plainly.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from ._common import add_json_flag, emit_json

HELP = "run the benchmark for a profile (today: the oracle on every task; the full pipeline is being built)"
EPISODES = {"smoke": 2, "quick": 5, "paper": 20}


def add_arguments(p) -> None:
    p.add_argument("--profile", default="quick", help=f"one of {', '.join(EPISODES)}")
    p.add_argument("--out", help="run directory (default runs/<profile>)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: cores)")
    add_json_flag(p)


def run(args) -> int:
    import numpy as np

    import benchmark.env as E
    from benchmark.tasks import TASKS
    from collectors.oracle import run_oracle

    if args.profile not in EPISODES:
        raise ValueError(f"unknown profile {args.profile!r}; valid profiles: {', '.join(EPISODES)}")
    out_dir = Path(args.out or f"runs/{args.profile}")
    out_dir.mkdir(parents=True, exist_ok=True)
    print("kinedex-bench: the full pipeline is not implemented yet; running the privileged oracle on "
          "every task (a solvability check), nothing else.", file=sys.stderr)
    n = EPISODES[args.profile]
    rows = []
    for task in TASKS.names():
        for hand in TASKS.get(task).hands:
            env = E.make(task, hand=hand, render=False)
            res = [run_oracle(env, s) for s in range(n)]
            rows.append({"task": task, "hand": hand, "episodes": n, "successes": sum(r.success for r in res),
                         "mean_duration_s": float(np.mean([r.duration_s for r in res]))})
            print(f"  oracle {task:22s} {hand:8s} {rows[-1]['successes']}/{n}", file=sys.stderr)
    summary = {"profile": args.profile, "stage": "oracle_only", "oracle": rows}
    tmp = out_dir / "oracle.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2))
    os.replace(tmp, out_dir / "oracle.json")
    if args.json:
        emit_json(summary)
    else:
        print(f"wrote {out_dir / 'oracle.json'}")
    return 0
