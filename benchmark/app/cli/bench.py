"""kinedex-bench bench --profile P [--out DIR] [--workers N] [--executor local|ray] [--collectors a,b] [--only S]"""

from __future__ import annotations

from ._common import add_json_flag, emit_json

HELP = "run the whole benchmark (collect -> preprocess -> train -> eval -> report) for a profile; resumable"


def add_arguments(p) -> None:
    # the names are typed, not read from the registry: importing it loads torch, 10x the CLI's
    # start-up (test_bench_help_names_every_registered_profile keeps the list whole)
    p.add_argument("--profile", default="quick", help="profile (benchmark/app/pipeline/profiles.py): smoke, quick, "
                                                      "collection, demos, demos_unseen, demos_inspire, state, paper "
                                                      "(default quick)")
    p.add_argument("--out", help="run directory (default runs/<profile>)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: number of cores)")
    p.add_argument("--executor", default="local", help="local (default) or ray")
    p.add_argument("--address", default=None, help="Ray cluster address (auto or HOST:PORT) with --executor ray")
    p.add_argument("--only", help="run only these stages (and their inputs), e.g. collect or collect,preprocess; "
                                  "valid: collect, preprocess, quality, train, eval")
    p.add_argument("--collectors", help="collectors of the collection comparison, e.g. kinesthetic,teleop,myplugin")
    p.add_argument("--allow-version-change", action="store_true",
                   help="resume a run whose finished jobs were made with other versions of mujoco, pin, placo, "
                        "torch, numpy or Python (refused by default: the report then warns that it mixes them)")
    add_json_flag(p)


def run(args) -> int:
    import signal

    from benchmark.app.pipeline import run_bench
    from benchmark.app.pipeline.bench import make_executor

    def _terminate(signum, frame):   # `kill PID` stops the workers too, like Ctrl-C (finished jobs stay)
        raise KeyboardInterrupt(f"signal {signum}")

    signal.signal(signal.SIGTERM, _terminate)
    kw = {"address": args.address} if args.executor == "ray" else {}
    ex = make_executor(args.executor, args.workers, **kw)
    summary = run_bench(args.profile, out=args.out, executor=ex,
                        collectors=tuple(c for c in (args.collectors or "").split(",") if c),
                        only=tuple(s for s in (args.only or "").split(",") if s),
                        allow_version_change=args.allow_version_change)
    if args.json:
        emit_json(summary)
    else:
        print(f"done: {summary['done']}/{summary['jobs']} jobs ({summary['reused']} reused, {summary['failed']} failed,"
              f" {summary['skipped']} skipped) in {summary['wall_s']} s; report: {summary['report']}")
    return 0 if summary["failed"] == 0 and summary["skipped"] == 0 else 1
