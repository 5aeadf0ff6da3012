"""kinedex-bench eval --checkpoint CKPT --variant V --trials N --seed S [--batch B] [--video DIR] [--json]"""

from __future__ import annotations

from ._common import add_json_flag, emit_json

HELP = "evaluate a checkpoint in its task (read from the checkpoint) on paired seeds S..S+N-1"


def add_arguments(p) -> None:
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--variant", default=None, help="default: the checkpoint's own variant")
    p.add_argument("--trials", type=int, default=5)
    p.add_argument("--seed", type=int, default=10_000, help="first evaluation seed (paired across variants)")
    p.add_argument("--max-s", type=float, default=None, help="cap on the episode length in seconds")
    p.add_argument("--batch", type=int, default=5,
                   help="trials run in lockstep with batched inference (default 5, as the benchmark's eval jobs: "
                        "the same seeds in the same blocks give the benchmark's outcomes)")
    p.add_argument("--video", help="folder for one mp4 per trial (front view)")
    p.add_argument("--traces", help="folder for per-trial predicted vs sensed force traces (npz)")
    add_json_flag(p)


def run(args) -> int:
    import sys
    from collections import Counter
    from pathlib import Path

    import numpy as np
    from tqdm import tqdm

    import benchmark.env as E
    from policies.checkpoint import load_policy
    from policies.ensembling import TemporalEnsembler
    from policies.rollout import run_policy_episodes
    from policies.variants import get_variant

    if args.trials < 1:
        raise ValueError("--trials must be >= 1")
    policy = load_policy(args.checkpoint)
    info = policy.checkpoint_info
    meta = info.get("metadata") or {}
    if "task" not in meta:
        raise ValueError(f"{args.checkpoint} carries no task metadata (trained outside kinedex-bench?)")
    variant = get_variant(args.variant or info["variant"])
    if variant.checkpoint_variant != info["variant"]:
        raise ValueError(f"variant {variant.name!r} is evaluated with a {variant.checkpoint_variant!r} checkpoint, "
                         f"this one is {info['variant']!r}")
    if args.batch < 1:
        raise ValueError("--batch must be >= 1")

    def make_env():
        env = E.make(meta["task"], hand=meta["hand"], height=meta["height"], width=meta["width"],
                     force_control=variant.force_control)
        if args.video:
            from benchmark.video import FrameRecorder

            return FrameRecorder(env)
        return env

    seeds = [args.seed + i for i in range(args.trials)]
    envs = [make_env() for _ in range(min(args.batch, args.trials))]
    max_s = args.max_s or envs[0].task.params.max_duration_s
    results = []
    bar = tqdm(total=args.trials, desc=f"eval {meta['task']}/{variant.name}", file=sys.stderr,
               disable=not sys.stderr.isatty())
    for b in range(0, len(seeds), args.batch):
        block = seeds[b:b + args.batch]
        runs = run_policy_episodes(envs, policy, variant, block, max_steps=int(round(max_s * 10)),
                                   make_ensembler=lambda: TemporalEnsembler.from_adaptation_rate(-0.01))
        for env, seed, r in zip(envs, block, runs):
            if args.video:
                env.save(Path(args.video) / f"{meta['task']}_{variant.name}_{seed}.mp4",
                         caption=f"{meta['task']} {variant.name} seed {seed}")
            if args.traces:
                Path(args.traces).mkdir(parents=True, exist_ok=True)
                np.savez_compressed(Path(args.traces) / f"{meta['task']}__{variant.name}__{seed}.npz",
                                    t=np.arange(len(r["sensed_force"])) / 10.0, predicted=r["predicted_force"],
                                    sensed=r["sensed_force"])
            results.append(r)
        bar.update(len(block))
    bar.close()
    for env in envs:
        env.close()
    out = {"task": meta["task"], "variant": variant.name, "trials": len(results),
           "successes": int(sum(r["success"] for r in results)),
           "failures": dict(Counter(r["failure_reason"] for r in results if not r["success"])),
           "seeds": seeds}
    if args.json:
        emit_json(out)
    else:
        print(f"{out['task']} / {out['variant']}: {out['successes']}/{out['trials']} successes, "
              f"failures {out['failures']}")
    return 0
