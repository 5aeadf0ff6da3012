"""kinedex-bench export --dataset STORE --format lerobot --out DIR [--repo-id NAME] [--all]"""

from __future__ import annotations

from ._common import add_json_flag, emit_json

HELP = "export an episode store to another dataset format (lerobot: LeRobotDataset v3.0 with tactile)"


def add_arguments(p) -> None:
    p.add_argument("--dataset", required=True, help="episode store (a folder written by collect or bench)")
    p.add_argument("--format", default="lerobot", help="output format; valid: lerobot (default)")
    p.add_argument("--out", required=True, help="output folder (must not exist or be empty, unless --overwrite)")
    p.add_argument("--repo-id", help="dataset name recorded in the export (default: the --out folder's name)")
    p.add_argument("--all", action="store_true", help="export failed attempts too (flagged in the episode table)")
    p.add_argument("--codec", default="libx264", help="video codec given to PyAV (default libx264)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing, non-empty --out")
    add_json_flag(p)


def run(args) -> int:
    from benchmark.dataset.lerobot import EXPORTERS

    if args.format not in EXPORTERS:
        raise ValueError(f"unknown export format {args.format!r}; valid formats: {', '.join(sorted(EXPORTERS))}")
    summary = EXPORTERS[args.format](args.dataset, args.out, repo_id=args.repo_id, include_failures=args.all,
                                     codec=args.codec, overwrite=args.overwrite, progress=not args.json)
    if args.json:
        emit_json(summary)
    else:
        print(f"wrote {summary['episodes']} episodes ({summary['frames']} frames, {summary['fps']} fps) to "
              f"{summary['out']}; features: {', '.join(summary['features'])}")
    return 0
