"""kinedex-bench results-doc --run DIR [--out FILE]"""

from __future__ import annotations

NAME = "results-doc"
HELP = "write a run's results as a Markdown page for docs/ (filled from its stored results, never typed)"


def add_arguments(p) -> None:
    p.add_argument("--run", required=True, help="run directory (holds results/trials.csv)")
    p.add_argument("--out", help="Markdown file (default docs/results_<profile>.md)")


def run(args) -> int:
    import json
    from pathlib import Path

    from reports.results_doc import write_results_doc

    if not (Path(args.run) / "results" / "trials.csv").exists():
        raise FileNotFoundError(f"{args.run} has no results/trials.csv: run `kinedex-bench bench` first")
    info = Path(args.run) / "results" / "run_info.json"
    profile = json.loads(info.read_text()).get("profile", Path(args.run).name) if info.exists() else Path(args.run).name
    out = write_results_doc(args.run, args.out or f"docs/results_{profile}.md")
    print(f"wrote {out}")
    return 0
