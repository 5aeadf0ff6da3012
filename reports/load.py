"""Loading a run's stored results for the report: the trials table and every side file, with the
problems of unreadable side files collected instead of raised (see :mod:`reports.schema`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from reports import clips as C
from reports.schema import (
    STUDIES,
    Expected,
    ForceTrace,
    RunLayout,
    SchemaError,
    load_expected,
    load_force_trace,
    load_run_info,
    read_inpainting_quality,
    read_trials,
)


@dataclass
class RunData:
    """Everything a report is computed from."""

    layout: RunLayout
    trials_path: Path
    trials: pd.DataFrame
    plan: Expected
    plan_source: str
    run_info: dict = field(default_factory=dict)
    traces: list[ForceTrace] = field(default_factory=list)
    quality: pd.DataFrame | None = None
    clips: pd.DataFrame | None = None
    problems: list[str] = field(default_factory=list)

    @property
    def trials_rel(self) -> str:
        """The trials table's path relative to the run directory (absolute when outside it)."""
        try:
            return str(self.trials_path.relative_to(self.layout.run_dir))
        except ValueError:
            return str(self.trials_path)

    def study_counts(self) -> dict[str, int]:
        counts = self.trials["study"].value_counts()
        return {s: int(counts.get(s, 0)) for s in STUDIES}


def resolve_expected(expected, layout: RunLayout) -> tuple[Expected, str]:
    if expected is None:
        if layout.expected_json.is_file():
            return load_expected(layout.expected_json), str(layout.expected_json)
        return Expected(), "none (expected cells inferred from the recorded trials)"
    if isinstance(expected, Expected):
        return expected, "passed to build_report"
    if isinstance(expected, (str, Path)):
        return load_expected(expected), str(expected)
    return Expected.from_dict(expected), "passed to build_report"


def load_traces(directory: Path, problems: list[str]) -> list[ForceTrace]:
    if not directory.is_dir():
        return []
    out = []
    for p in sorted(directory.glob("*.npz")):
        try:
            out.append(load_force_trace(p))
        except SchemaError as exc:
            problems.append(str(exc))
    return sorted(out, key=lambda tr: (tr.task, tr.variant, tr.seed))


def load_run(run_dir: str | Path, expected: Expected | Mapping | str | Path | None = None) -> RunData:
    """The run's results. Raises FileNotFoundError without a trials table and SchemaError when it
    does not follow the schema; unreadable side files become ``problems``."""
    layout = RunLayout.of(Path(run_dir))
    trials_path = layout.trials_path()
    data = RunData(layout, trials_path, read_trials(trials_path), *resolve_expected(expected, layout))
    try:
        data.run_info = load_run_info(layout.run_info_json)
    except SchemaError as exc:
        data.problems.append(str(exc))
    data.traces = load_traces(layout.force_traces_dir, data.problems)
    try:
        data.clips = C.read_clips(layout.results_dir / "clips.csv")
    except ValueError as exc:
        data.problems.append(str(exc))
        data.clips = C.read_clips(Path("/nonexistent"))
    if layout.inpainting_csv.is_file():
        try:
            data.quality = read_inpainting_quality(layout.inpainting_csv)
        except SchemaError as exc:
            data.problems.append(str(exc))
    return data
