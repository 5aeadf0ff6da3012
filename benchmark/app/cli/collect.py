"""kinedex-bench collect --task T --collector C --hand H --episodes N --seed S --out DIR [--json]
[--height 96 --width 128] [--max-demo-s X] [--operator-preset default|ideal] [--operator.<param> value ...]"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

from ._common import add_json_flag, add_operator_preset_flag, emit_json, operator_overrides

HELP = "collect demonstration attempts with a collector (kinesthetic, teleop, oracle or a plugin) into an episode store"


def add_arguments(p) -> None:
    p.add_argument("--task", required=True)
    p.add_argument("--collector", default="kinesthetic", help="collector name (kinedex-bench list collectors)")
    p.add_argument("--hand", default="inspire")
    p.add_argument("--episodes", type=int, default=1, help="attempts; seeds S .. S+N-1")
    p.add_argument("--seed", type=int, default=0, help="first seed")
    p.add_argument("--out", required=True, help="episode store directory (created, or appended to)")
    p.add_argument("--height", type=int, default=96)
    p.add_argument("--width", type=int, default=128)
    p.add_argument("--max-demo-s", type=float, default=None, help="cap each attempt (simulated s); capped = failed")
    add_operator_preset_flag(p)
    add_json_flag(p)
    p.epilog = "operator parameters: --operator.<name> <value> (see collectors/operator/params.py), e.g. " \
               "--operator.video_delay_ms 0"
    p.set_defaults(_accepts_extra=True)


def _same_config(meta: dict, collector, task: str, hand: str) -> bool:
    return (meta.get("collector") == collector.name and meta.get("task") == task and meta.get("hand") == hand
            and (meta.get("operator") or {}) == collector.operator.to_dict())


def collect_seeds(collector, task: str, hand: str, seeds, out, height: int = 96, width: int = 128,
                  progress: bool | None = None, desc: str | None = None) -> list[dict]:
    """Collect one attempt per seed into the store at ``out`` (created if missing), skipping seeds
    already recorded there with the same collector, task, hand and operator parameters. Returns one
    row per seed: seed, success, failure_reason, duration_s, cpu_s (None where the stored attempt
    has none), phase_timeouts (:func:`phase_timeouts`), resumed."""
    from tqdm import tqdm

    from benchmark.dataset import EpisodeStore
    from collectors import make_collection_env

    path = Path(out)
    store = EpisodeStore.open(path, "a") if (path / "kinedex_manifest.json").exists() else EpisodeStore.create(path)
    have = {int(m["seed"]): m for m in store.metas() if _same_config(m, collector, task, hand)}
    todo = [s for s in seeds if int(s) not in have]
    env = make_collection_env(collector, task, hand, height, width) if todo else None
    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(total=len(seeds), initial=len(seeds) - len(todo), desc=desc or f"{collector.name} {task}/{hand}",
               file=sys.stderr, disable=not show)
    try:
        for s in todo:
            ep = collector.record(env, task, int(s))
            store.append(ep)
            have[int(s)] = ep.meta
            bar.update(1)
            bar.set_postfix(ok=sum(bool(have[k]["success"]) for k in have if k in set(map(int, seeds))))
    finally:
        bar.close()
        if env is not None:
            env.close()
    todo_set = set(map(int, todo))
    return [{"seed": int(s), "success": bool(have[int(s)]["success"]),
             "failure_reason": have[int(s)].get("failure_reason") or "",
             "duration_s": float(have[int(s)]["duration_s"]), "cpu_s": have[int(s)].get("cpu_s"),
             "phase_timeouts": phase_timeouts(have[int(s)]), "resumed": int(s) not in todo_set} for s in seeds]


def phase_timeouts(meta: dict) -> int | None:
    """How many of an attempt's skill phases ended on their timeout (None: the collector logs no phases)."""
    log = (meta.get("collector_info") or {}).get("phase_log")
    return None if log is None else sum(p[3] == "timeout" for p in log)


def summarise(rows: list[dict]) -> dict:
    import numpy as np

    ok = [r["duration_s"] for r in rows if r["success"]]
    cpu = [r.get("cpu_s") for r in rows]
    timeouts = [r.get("phase_timeouts") for r in rows if r["success"]]
    return {"attempts": len(rows), "successes": len(ok),
            # phases that ended on their timeout, per successful demo (None: no phase log)
            "phase_timeouts_per_success": float(np.mean(timeouts)) if ok and None not in timeouts else None,
            # the compute cost of the demos: every attempt's CPU seconds, failed ones included
            "cpu_s_per_success": float(sum(cpu) / len(ok)) if ok and None not in cpu else None,
            "failures": dict(Counter(r["failure_reason"] for r in rows if not r["success"])),
            "median_demo_s": float(np.median(ok)) if ok else None,
            "mean_demo_s": float(np.mean(ok)) if ok else None,
            "total_s_for_successes": float(np.sum(ok)) if ok else 0.0}


def run(args) -> int:
    from collectors import make_collector

    if args.episodes < 1:
        raise ValueError("--episodes must be >= 1")
    overrides = operator_overrides(args)
    kw = {} if args.max_demo_s is None else {"max_demo_s": args.max_demo_s}
    collector = make_collector(args.collector, overrides, **kw)
    seeds = list(range(args.seed, args.seed + args.episodes))
    rows = collect_seeds(collector, args.task, args.hand, seeds, args.out, args.height, args.width)
    out = summarise(rows)
    out.update(task=args.task, collector=args.collector, hand=args.hand, out=str(args.out),
               operator_preset=collector.operator.preset_name,
               resumed=sum(r["resumed"] for r in rows))
    if args.json:
        emit_json(out)
    else:
        med = "-" if out["median_demo_s"] is None else f"{out['median_demo_s']:.1f} s"
        cpu = "" if out["cpu_s_per_success"] is None else f", {out['cpu_s_per_success']:.1f} CPU-s per success"
        print(f"{args.collector} {args.task}/{args.hand}: {out['successes']}/{out['attempts']} successes, "
              f"failures {out['failures'] or '{}'}, median demo {med}{cpu} -> {args.out}")
    return 0
