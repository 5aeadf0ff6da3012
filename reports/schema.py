"""The stored results a report is built from: the tidy trials table and its side files.

Run-directory layout read by :func:`reports.build.build_report`::

    <run>/results/trials.csv            tidy trials table, one row per trial (always supported)
    <run>/results/trials.parquet        alternative, used only when trials.csv is absent
                                        (needs pyarrow or fastparquet)
    <run>/results/force_traces/<task>__<variant>__<seed>.npz
                                        arrays t (T,) s, predicted (T,5) N, sensed (T,5) N
                                        (finger order thumb, index, middle, ring, pinky)
    <run>/results/inpainting_quality.csv
                                        occlusion-inpainting image quality (INPAINTING_COLUMNS)
    <run>/results/expected.json         optional: what the run planned (see load_expected)
    <run>/results/run_info.json         optional: provenance (git commit, package version, ...)
    <run>/report/                       written by the report builder (default output)

Every side file is optional; only the trials table is required.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from reports.paper import VARIANT_LABELS

STUDIES: tuple[str, ...] = ("collection", "policy", "policy_state", "teleop_vs_kinesthetic", "sweep", "attribution")
#: the paper's variants in its table's order (reports import no actor: the implementation's registry is
#: policies.variants; a plugin variant sorts after these, by name)
VARIANTS: tuple[str, ...] = tuple(VARIANT_LABELS)
COLLECTORS: tuple[str, ...] = ("kinesthetic", "teleop")
FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")


class SchemaError(ValueError):
    """Stored results do not follow the schema; the message names the file and what is wrong."""


@dataclass(frozen=True)
class Column:
    name: str
    dtype: str
    meaning: str


TRIAL_COLUMNS: tuple[Column, ...] = (
    Column(
        "study",
        "str",
        'which study the trial belongs to: one of "collection", "policy", "policy_state" (the same '
        'policies from privileged state), "teleop_vs_kinesthetic", "sweep", "attribution" (collection '
        'attempts of the factor attribution: param "configuration", value the configuration\'s name)',
    ),
    Column("task", "str", 'task name, e.g. "bottle_picking"'),
    Column("hand", "str", 'robot hand, e.g. "inspire" (collection) or "xhand" (policy)'),
    Column(
        "collector",
        "str",
        'collection method: "kinesthetic", "teleop" or a plugin name; for '
        "policy rows the collector whose demonstrations trained the policy",
    ),
    Column(
        "variant",
        "str",
        'policy variant: "full", "no_force_control", "no_tactile", '
        '"no_inpainting" (or a plugin variant); "" for collection rows',
    ),
    Column("seed", "Int64", "random seed of the attempt / evaluation trial"),
    Column("success", "bool", "whether the attempt produced a successful demo / the trial succeeded"),
    Column("failure_reason", "str", 'short machine-readable cause of failure, "" on success'),
    Column(
        "duration_s",
        "float64",
        "duration of the attempt / trial in seconds of simulated time (NaN if unknown)",
    ),
    Column("param", "str", 'swept parameter for sweep rows, e.g. "operator.video_delay_ms"; "configuration" for '
                           'attribution rows; "" otherwise'),
    Column(
        "value",
        "float64 or str",
        "value of the swept parameter (float64 when every recorded value "
        'is numeric, else str); NaN / "" for non-sweep rows',
    ),
    Column("trial_id", "str", "unique identifier of the trial within the run"),
)
TRIAL_COLUMN_NAMES: tuple[str, ...] = tuple(c.name for c in TRIAL_COLUMNS)
TIME_COLUMN = re.compile(r"^time_([a-z][a-z0-9_]*)_s$")
"""Names of the optional columns ``time_<activity>_s`` (see :data:`OPTIONAL_TRIAL_COLUMNS`)."""
OPTIONAL_TRIAL_COLUMNS: tuple[Column, ...] = (
    Column(
        "time_<activity>_s",
        "float64",
        "optional, one per activity of the simulated operator (moving, correcting, waiting, stopped, grasping, "
        "holding, timeout, other): seconds of the attempt spent in it; a row's sum is its duration_s; NaN where "
        "not recorded (policy rows, collectors without a simulated operator)",
    ),
    Column(
        "cpu_s",
        "float64",
        "optional: CPU seconds the collection attempt cost (simulation, rendering, operator model; "
        "``Collector.record``); NaN where not recorded (policy rows, attempts stored before it was)",
    ),
)
#: optional float columns other than the ``time_<activity>_s`` family
FLOAT_COLUMNS = ("cpu_s",)
_STR_COLUMNS = ("study", "task", "hand", "collector", "variant", "failure_reason", "param", "trial_id")

INPAINTING_COLUMNS: tuple[Column, ...] = (
    Column("task", "str", "task whose recorded camera frames were inpainted"),
    Column("segmenter", "str", "hand/arm segmentation method producing the occlusion mask"),
    Column("inpainter", "str", "inpainting method filling the masked region"),
    Column("view", "str", "camera view"),
    Column("psnr_masked", "float64", "PSNR (dB) inside the occlusion mask against the unoccluded render"),
    Column("ssim_masked", "float64", "SSIM inside the occlusion mask"),
    Column("psnr_full", "float64", "PSNR (dB) over the full frame"),
    Column("ssim_full", "float64", "SSIM over the full frame"),
    Column("mask_iou", "float64", "IoU of the predicted occlusion mask with the ground-truth mask"),
    Column("frames", "int64", "number of frames averaged"),
)
INPAINTING_COLUMN_NAMES: tuple[str, ...] = tuple(c.name for c in INPAINTING_COLUMNS)

_TRUE = {"true", "1", "yes", "y", "t", "1.0"}
_FALSE = {"false", "0", "no", "n", "f", "0.0"}


def describe_schema() -> str:
    """The trials-table schema as a Markdown table (used in the report and in docs)."""
    lines = ["| column | dtype | meaning |", "|---|---|---|"]
    lines += [f"| `{c.name}` | {c.dtype} | {c.meaning} |" for c in (*TRIAL_COLUMNS, *OPTIONAL_TRIAL_COLUMNS)]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# Run-directory layout
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunLayout:
    """Paths of a run directory (see the module docstring)."""

    run_dir: Path

    @classmethod
    def of(cls, run_dir: str | Path) -> RunLayout:
        return cls(Path(run_dir))

    @property
    def results_dir(self) -> Path:
        return self.run_dir / "results"

    @property
    def trials_csv(self) -> Path:
        return self.results_dir / "trials.csv"

    @property
    def trials_parquet(self) -> Path:
        return self.results_dir / "trials.parquet"

    @property
    def force_traces_dir(self) -> Path:
        return self.results_dir / "force_traces"

    @property
    def inpainting_csv(self) -> Path:
        return self.results_dir / "inpainting_quality.csv"

    @property
    def expected_json(self) -> Path:
        return self.results_dir / "expected.json"

    @property
    def run_info_json(self) -> Path:
        return self.results_dir / "run_info.json"

    @property
    def report_dir(self) -> Path:
        return self.run_dir / "report"

    def trials_path(self) -> Path:
        """``trials.csv`` if present, else ``trials.parquet``; FileNotFoundError naming both."""
        if self.trials_csv.is_file():
            return self.trials_csv
        if self.trials_parquet.is_file():
            return self.trials_parquet
        raise FileNotFoundError(
            f"no trials table in {self.results_dir}: expected {self.trials_csv.name} "
            f"(or {self.trials_parquet.name})"
        )


# --------------------------------------------------------------------------------------------
# Trials table
# --------------------------------------------------------------------------------------------
def _parse_bool(series: pd.Series, source: str) -> pd.Series:
    if pd.api.types.is_bool_dtype(series.dtype):
        return series.astype(bool)
    text = series.astype(str).str.strip().str.lower()
    bad = ~(text.isin(_TRUE) | text.isin(_FALSE))
    if bad.any():
        rows = list(np.flatnonzero(bad.to_numpy())[:5])
        raise SchemaError(
            f"{source}: column 'success' must be true/false; bad values "
            f"{sorted(set(series[bad].astype(str)))[:5]} at row(s) {rows}"
        )
    return text.isin(_TRUE)


def _parse_float(series: pd.Series, name: str, source: str) -> pd.Series:
    text = series.astype(str).str.strip()
    empty = series.isna() | text.isin(["", "nan", "NaN", "None", "<NA>"])
    num = pd.to_numeric(text.where(~empty, "nan"), errors="coerce")
    bad = num.isna() & ~empty
    if bad.any():
        raise SchemaError(
            f"{source}: column {name!r} must be numeric; bad values {sorted(set(text[bad]))[:5]}"
        )
    return num.astype("float64")


def _parse_value(series: pd.Series) -> pd.Series:
    """float64 when every non-empty value is numeric, else str ("" for empty)."""
    if pd.api.types.is_numeric_dtype(series.dtype):
        return series.astype("float64")
    text = series.astype(str).str.strip()
    empty = text.isin(["", "nan", "NaN", "None", "<NA>"])
    num = pd.to_numeric(text.where(~empty, "nan"), errors="coerce")
    if not (num.isna() & ~empty).any():
        return num.astype("float64")
    return text.where(~empty, "").astype(object)


def format_value(v) -> str:
    """Canonical text of a sweep value: ``200``, ``0.5``, ``"inspire"``; ``""`` for missing."""
    if v is None:
        return ""
    if isinstance(v, (float, np.floating)) and math.isnan(v):
        return ""
    s = str(v).strip()
    if s in ("", "nan", "NaN", "None", "<NA>"):
        return ""
    try:
        f = float(s)
    except ValueError:
        return s
    if math.isfinite(f) and f == int(f):
        return str(int(f))
    return f"{f:g}"


def validate_trials(df: pd.DataFrame, source: str = "trials table") -> pd.DataFrame:
    """Check ``df`` against :data:`TRIAL_COLUMNS` and return a normalised copy.

    Raises :class:`SchemaError` naming the missing columns, bad values, unknown studies or
    duplicate ``trial_id`` values. Extra columns are kept after the schema's columns.
    """
    missing = [c for c in TRIAL_COLUMN_NAMES if c not in df.columns]
    if missing:
        raise SchemaError(
            f"{source}: missing column(s) {', '.join(missing)}; the trials table needs "
            f"{', '.join(TRIAL_COLUMN_NAMES)}"
        )
    out = pd.DataFrame(index=pd.RangeIndex(len(df)))
    src = df.reset_index(drop=True)
    for c in _STR_COLUMNS:
        out[c] = src[c].astype(object).where(src[c].notna(), "").astype(str).str.strip()
        out.loc[out[c].isin(["nan", "None", "<NA>"]), c] = ""
    out["success"] = _parse_bool(src["success"], source)
    seed = _parse_float(src["seed"], "seed", source)
    nonint = seed.notna() & (seed != seed.round())
    if nonint.any():
        raise SchemaError(f"{source}: column 'seed' must hold integers; got {sorted(set(seed[nonint]))[:5]}")
    out["seed"] = seed.astype("Int64")
    out["duration_s"] = _parse_float(src["duration_s"], "duration_s", source)
    if (out["duration_s"] < 0).any():
        raise SchemaError(f"{source}: column 'duration_s' has negative values")
    out["value"] = _parse_value(src["value"])
    out = out[list(TRIAL_COLUMN_NAMES)]
    for c in df.columns:
        if c not in TRIAL_COLUMN_NAMES:
            out[c] = (_parse_float(src[c], c, source) if TIME_COLUMN.match(str(c)) or c in FLOAT_COLUMNS
                      else src[c].to_numpy())

    bad_study = ~out["study"].isin(STUDIES)
    if bad_study.any():
        raise SchemaError(
            f"{source}: unknown study value(s) {sorted(set(out.loc[bad_study, 'study']))}; "
            f"valid: {', '.join(STUDIES)}"
        )
    if (out["task"] == "").any():
        raise SchemaError(f"{source}: column 'task' is empty in {int((out['task'] == '').sum())} row(s)")
    if (out["trial_id"] == "").any():
        raise SchemaError(
            f"{source}: column 'trial_id' is empty in {int((out['trial_id'] == '').sum())} row(s)"
        )
    dup = out["trial_id"].duplicated(keep=False)
    if dup.any():
        raise SchemaError(
            f"{source}: duplicate trial_id value(s) {sorted(set(out.loc[dup, 'trial_id']))[:5]}"
        )
    no_param = out["study"].isin(("sweep", "attribution")) & (out["param"] == "")
    if no_param.any():
        raise SchemaError(f"{source}: {int(no_param.sum())} sweep or attribution row(s) have an empty 'param'")
    out.loc[out["success"], "failure_reason"] = ""
    return out


def read_trials(path: str | Path) -> pd.DataFrame:
    """Read and validate a trials table (``.csv`` always; ``.parquet`` with pyarrow/fastparquet)."""
    path = Path(path)
    if path.is_dir():
        path = RunLayout.of(path).trials_path() if (path / "results").is_dir() else path / "trials.csv"
    if not path.is_file():
        raise FileNotFoundError(f"trials table not found: {path}")
    if path.suffix == ".parquet":
        try:
            df = pd.read_parquet(path)
        except ImportError as exc:
            raise SchemaError(
                f"{path}: reading parquet needs pyarrow or fastparquet ({exc}); store trials.csv instead"
            ) from exc
    else:
        try:
            df = pd.read_csv(path, dtype=str, keep_default_na=False)
        except pd.errors.EmptyDataError as exc:
            raise SchemaError(
                f"{path}: empty file; missing column(s) {', '.join(TRIAL_COLUMN_NAMES)}"
            ) from exc
    return validate_trials(df, source=str(path))


def write_trials(df: pd.DataFrame, path: str | Path) -> Path:
    """Write a (validated) trials table as CSV, or parquet when ``path`` ends in ``.parquet``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    df = validate_trials(df)
    if path.suffix == ".parquet":
        df.to_parquet(path, index=False)
    else:
        df.to_csv(path, index=False)
    return path


# --------------------------------------------------------------------------------------------
# Force traces
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ForceTrace:
    """Predicted vs sensed fingertip forces of one policy trial (newtons, FINGERS order)."""

    task: str
    variant: str
    seed: int
    t: np.ndarray
    predicted: np.ndarray
    sensed: np.ndarray
    path: Path | None = None


def force_trace_name(task: str, variant: str, seed: int) -> str:
    return f"{task}__{variant}__{int(seed)}.npz"


def load_force_trace(path: str | Path) -> ForceTrace:
    path = Path(path)
    parts = path.stem.split("__")
    if len(parts) != 3:
        raise SchemaError(f"{path}: force trace files are named <task>__<variant>__<seed>.npz")
    task, variant, seed_s = parts
    try:
        seed = int(seed_s)
    except ValueError:
        raise SchemaError(f"{path}: seed {seed_s!r} in the file name is not an integer") from None
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: np.asarray(z[k], dtype=float) for k in z.files}
    except (OSError, ValueError) as exc:
        raise SchemaError(f"{path}: not a readable .npz file ({exc})") from exc
    missing = [k for k in ("t", "predicted", "sensed") if k not in arrays]
    if missing:
        raise SchemaError(f"{path}: missing array(s) {', '.join(missing)}; need t, predicted, sensed")
    t, pred, sens = arrays["t"], arrays["predicted"], arrays["sensed"]
    if t.ndim != 1:
        raise SchemaError(f"{path}: 't' must have shape (T,), got {t.shape}")
    for name, a in (("predicted", pred), ("sensed", sens)):
        if a.shape != (t.shape[0], len(FINGERS)):
            raise SchemaError(f"{path}: {name!r} must have shape (T, 5) = ({t.shape[0]}, 5), got {a.shape}")
    return ForceTrace(task, variant, seed, t, pred, sens, path)


def write_force_trace(
    directory: str | Path, task: str, variant: str, seed: int, t, predicted, sensed
) -> Path:
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / force_trace_name(task, variant, seed)
    np.savez(
        path, t=np.asarray(t, float), predicted=np.asarray(predicted, float), sensed=np.asarray(sensed, float)
    )
    return path


def load_force_traces(directory: str | Path) -> list[ForceTrace]:
    """Every ``*.npz`` trace in ``directory`` (empty list if the folder does not exist)."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    traces = [load_force_trace(p) for p in sorted(directory.glob("*.npz"))]
    return sorted(traces, key=lambda tr: (tr.task, tr.variant, tr.seed))


# --------------------------------------------------------------------------------------------
# Inpainting quality
# --------------------------------------------------------------------------------------------
def validate_inpainting(df: pd.DataFrame, source: str = "inpainting quality table") -> pd.DataFrame:
    missing = [c for c in INPAINTING_COLUMN_NAMES if c not in df.columns]
    if missing:
        raise SchemaError(
            f"{source}: missing column(s) {', '.join(missing)}; need {', '.join(INPAINTING_COLUMN_NAMES)}"
        )
    out = df.reset_index(drop=True).copy()
    for c in ("task", "segmenter", "inpainter", "view"):
        out[c] = out[c].astype(object).where(out[c].notna(), "").astype(str).str.strip()
    for c in ("psnr_masked", "ssim_masked", "psnr_full", "ssim_full", "mask_iou", "frames"):
        out[c] = _parse_float(out[c], c, source)
    out["frames"] = out["frames"].fillna(0).round().astype("int64")
    return out


def read_inpainting_quality(path: str | Path) -> pd.DataFrame:
    path = Path(path)
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError as exc:
        raise SchemaError(
            f"{path}: empty file; missing column(s) {', '.join(INPAINTING_COLUMN_NAMES)}"
        ) from exc
    return validate_inpainting(df, source=str(path))


# --------------------------------------------------------------------------------------------
# Expected (planned) cells
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StudyPlan:
    """What a run planned for one study; empty tuples mean "whatever was recorded"."""

    tasks: tuple[str, ...] = ()
    variants: tuple[str, ...] = ()
    collectors: tuple[str, ...] = ()
    params: Mapping[str, tuple[str, ...]] = field(default_factory=dict)  # values as format_value text
    trials_per_cell: int | None = None


@dataclass(frozen=True)
class Expected:
    """Planned tasks / variants / collectors / sweep values per study.

    ``expected.json`` (or the ``expected`` argument of ``build_report``) looks like::

        {"tasks": [...], "variants": [...], "collectors": [...], "trials_per_cell": 20,
         "studies": {"collection": {"tasks": [...], "collectors": [...]},
                     "policy": {"variants": [...], "collectors": ["kinesthetic"]},
                     "teleop_vs_kinesthetic": {"collectors": ["kinesthetic", "teleop"]},
                     "sweep": {"params": {"operator.video_delay_ms": [0, 100, 200]}},
                     "inpainting": {"tasks": [...]}}}

    Top-level keys apply to every study; a study's own entry overrides them. Every key is
    optional.
    """

    default: StudyPlan = field(default_factory=StudyPlan)
    studies: Mapping[str, StudyPlan] = field(default_factory=dict)

    def for_study(self, study: str) -> StudyPlan:
        return self.studies.get(study, self.default)

    @classmethod
    def from_dict(cls, d: Mapping | None) -> Expected:
        if not d:
            return cls()
        if not isinstance(d, Mapping):
            raise SchemaError(f"expected plan must be a JSON object, got {type(d).__name__}")

        def strs(v, key) -> tuple[str, ...]:
            if v is None:
                return ()
            if isinstance(v, str) or not isinstance(v, Iterable):
                raise SchemaError(f"expected plan: {key!r} must be a list of names")
            return tuple(str(x) for x in v)

        def plan(m: Mapping, base: StudyPlan) -> StudyPlan:
            params = m.get("params")
            if params is not None and not isinstance(params, Mapping):
                raise SchemaError("expected plan: 'params' must map parameter name -> list of values")
            tpc = m.get("trials_per_cell", base.trials_per_cell)
            return StudyPlan(
                tasks=strs(m["tasks"], "tasks") if "tasks" in m else base.tasks,
                variants=strs(m["variants"], "variants") if "variants" in m else base.variants,
                collectors=strs(m["collectors"], "collectors") if "collectors" in m else base.collectors,
                params=(
                    {str(k): tuple(format_value(x) for x in v) for k, v in params.items()}
                    if params is not None
                    else dict(base.params)
                ),
                trials_per_cell=int(tpc) if tpc is not None else None,
            )

        default = plan(d, StudyPlan())
        studies = {}
        for name, m in (d.get("studies") or {}).items():
            if not isinstance(m, Mapping):
                raise SchemaError(f"expected plan: studies.{name} must be an object")
            studies[str(name)] = plan(m, default)
        return cls(default, studies)


def load_expected(path: str | Path) -> Expected:
    path = Path(path)
    try:
        return Expected.from_dict(json.loads(path.read_text()))
    except json.JSONDecodeError as exc:
        raise SchemaError(f"{path}: not valid JSON ({exc})") from exc


def load_run_info(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        return {}
    try:
        info = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise SchemaError(f"{path}: not valid JSON ({exc})") from exc
    if not isinstance(info, dict):
        raise SchemaError(f"{path}: must hold a JSON object")
    return info
