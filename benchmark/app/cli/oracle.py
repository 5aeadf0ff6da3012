"""kinedex-bench oracle --task T --hand H --episodes N --seed S [--video out.mp4] [--json]"""

from __future__ import annotations

import sys
from collections import Counter

from ._common import add_json_flag, emit_json

HELP = "run the privileged oracle on a task: proves the task is solvable and its success check reachable"


def add_arguments(p) -> None:
    p.add_argument("--task", required=True)
    p.add_argument("--hand", default="xhand")
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--seed", type=int, default=0, help="first seed; episode i uses seed + i")
    p.add_argument("--video", help="write an mp4 of the front view (all episodes, one after another)")
    p.add_argument("--video-size", default="240x320", help="HxW of the video frames (default 240x320)")
    add_json_flag(p)


def run(args) -> int:
    import time

    import numpy as np
    from tqdm import tqdm

    import benchmark.env as E
    from benchmark.video import VideoWriter
    from collectors.oracle import run_oracle

    if args.episodes < 1:
        raise ValueError("--episodes must be >= 1")
    h, w = (int(x) for x in args.video_size.lower().split("x"))
    env = E.make(args.task, hand=args.hand, render=False)
    writer = VideoWriter(args.video, fps=10) if args.video else None
    recorder = None
    if writer is not None:
        from benchmark.sim.cameras import Cameras

        cams = Cameras(env.world.model, h, w, ("front",))

        def recorder(obs, action, info):
            caption = f"{args.task} {info['status']} t={info['time']:.1f}s"
            writer.write(cams.rgb(env.world.data)["front"], caption=caption)

    results = []
    t0 = time.perf_counter()
    for i in tqdm(range(args.episodes), desc=f"oracle {args.task}/{args.hand}", file=sys.stderr,
                  disable=not sys.stderr.isatty()):
        results.append(run_oracle(env, args.seed + i, recorder=recorder))
    wall = time.perf_counter() - t0
    if writer is not None:
        writer.close()
    fails = Counter(r.status for r in results if not r.success)
    out = {"task": args.task, "hand": args.hand, "episodes": len(results),
           "successes": sum(r.success for r in results), "failures": dict(fails),
           "mean_duration_s": float(np.mean([r.duration_s for r in results])),
           "real_time_factor": float(sum(r.duration_s for r in results) / wall) if writer is None else None}
    if args.video:
        out["video"] = args.video
    if args.json:
        emit_json(out)
    else:
        print(f"{out['task']} / {out['hand']}: {out['successes']}/{out['episodes']} successes, "
              f"failures {out['failures'] or '{}'}, mean duration {out['mean_duration_s']:.1f} s")
    return 0
