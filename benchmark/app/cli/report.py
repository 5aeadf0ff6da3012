"""kinedex-bench report --run DIR [--json]"""

from __future__ import annotations

from ._common import add_json_flag, emit_json

HELP = "regenerate every table, figure and the html/markdown report of a run from its stored results"


def add_arguments(p) -> None:
    p.add_argument("--run", required=True, help="run directory (holds results/trials.csv)")
    p.add_argument("--out", help="report directory (default <run>/report)")
    add_json_flag(p)


def run(args) -> int:
    from pathlib import Path

    from reports.build import build_report

    if not (Path(args.run) / "results" / "trials.csv").exists():
        raise FileNotFoundError(f"{args.run} has no results/trials.csv: run `kinedex-bench bench` first")
    import json
    import sys

    paths = build_report(args.run, args.out)
    warning = json.loads(Path(paths["summary.json"]).read_text()).get("version_warning")
    if warning:
        print(f"kinedex-bench report: WARNING: {warning}", file=sys.stderr)
    out = {"run": args.run, "files": {k: str(v) for k, v in paths.items()}, "version_warning": warning}
    if args.json:
        emit_json(out)
    else:
        print(f"wrote {len(paths)} files; open {paths.get('report.html', '')}")
    return 0
