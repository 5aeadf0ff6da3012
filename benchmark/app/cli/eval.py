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

    from tqdm import tqdm

    from policies.evaluate import evaluate_checkpoint, save_force_trace

    if args.trials < 1:
        raise ValueError("--trials must be >= 1")
    seeds = [args.seed + i for i in range(args.trials)]
    bar = tqdm(total=args.trials, desc=f"eval {Path(args.checkpoint).name}", file=sys.stderr,
               disable=not sys.stderr.isatty())

    def wrap_env(env):
        if args.video:
            from benchmark.video import FrameRecorder

            return FrameRecorder(env)
        return env

    def on_block(ev, block, envs):
        if args.video:
            for env, seed in zip(envs, block):
                env.save(Path(args.video) / f"{ev.task}_{ev.variant.name}_{seed}.mp4",
                         caption=f"{ev.task} {ev.variant.name} seed {seed}")
        bar.update(len(block))

    ev = evaluate_checkpoint(args.checkpoint, seeds, variant=args.variant, batch=args.batch, max_s=args.max_s,
                             wrap_env=wrap_env, on_block=on_block)
    bar.close()
    if args.traces:
        for seed, r in zip(seeds, ev.runs):
            save_force_trace(Path(args.traces) / f"{ev.task}__{ev.variant.name}__{seed}.npz", r)
    out = {"task": ev.task, "variant": ev.variant.name, "trials": len(ev.runs), "successes": ev.successes,
           "failures": dict(Counter(r["failure_reason"] for r in ev.runs if not r["success"])), "seeds": seeds}
    if args.json:
        emit_json(out)
    else:
        print(f"{out['task']} / {out['variant']}: {out['successes']}/{out['trials']} successes, "
              f"failures {out['failures']}")
    return 0
