"""The KineDex paper's reported numbers, as data.

Source: *KineDex: Learning Tactile-Informed Visuomotor Policies via Kinesthetic Teaching for
Dexterous Manipulation*, CoRL 2025. Every number here is a count of successes out of 20 trials
(``COLLECTION_TRIALS`` / ``POLICY_TRIALS``), except the collection time ratios, which the paper
states only qualitatively (no absolute times are given) and which are stored as a bound or an
approximate value with the paper's wording in ``note``.

Collector names follow the benchmark: ``"kinesthetic"`` (hand-over-hand teaching) and
``"teleop"`` (VR teleoperation); :func:`paper_collector` maps common aliases onto them.
"""

from __future__ import annotations

from dataclasses import dataclass

SOURCE = "KineDex (CoRL 2025)"
SOURCE_LONG = (
    "KineDex: Learning Tactile-Informed Visuomotor Policies via Kinesthetic Teaching for "
    "Dexterous Manipulation, Conference on Robot Learning (CoRL) 2025"
)

# --------------------------------------------------------------------------------------------
# Demonstration collection, Inspire hand: successful demonstrations out of 20 attempts.
# --------------------------------------------------------------------------------------------
COLLECTION_HAND = "inspire"
COLLECTION_TRIALS = 20
COLLECTION_TASKS: tuple[str, ...] = (
    "bottle_picking",
    "cup_picking",
    "cap_twisting",
    "charger_plugging",
    "syringe_pressing",
)
COLLECTION_SUCCESS: dict[str, dict[str, int]] = {
    "kinesthetic": dict(zip(COLLECTION_TASKS, (20, 20, 20, 18, 20))),
    "teleop": dict(zip(COLLECTION_TASKS, (19, 9, 7, 0, 4))),
}


@dataclass(frozen=True)
class PaperRatio:
    """A kinesthetic/teleop time ratio as the paper words it.

    ``relation`` is ``"<"`` (``value`` is an upper bound) or ``"≈"`` (approximate value).
    """

    value: float
    relation: str
    note: str

    def label(self) -> str:
        return f"{self.relation} {self.value:.2f}"

    def to_dict(self) -> dict:
        return {"value": self.value, "relation": self.relation, "note": self.note}


COLLECTION_TIME_RATIO: dict[str, PaperRatio] = {
    "bottle_picking": PaperRatio(
        1.0 / 3.0, "<", "kinesthetic demonstrations took under one third of the teleoperation time"
    ),
    "syringe_pressing": PaperRatio(
        0.5, "≈", "kinesthetic demonstrations took about half of the teleoperation time"
    ),
}

#: the paper's force-tracking figure (its Figure 4), in words: it gives curves, not numbers
FORCE_TRACKING_FINDING: dict[str, str] = {
    "full": "paper (Fig. 4): the sensed thumb force follows the predicted one",
    "no_force_control": "paper (Fig. 4): the sensed thumb force stays flat while the predicted one rises",
}

# --------------------------------------------------------------------------------------------
# Policy inference, XHand: successes out of 20 evaluation trials, policies trained on
# kinesthetic demonstrations.
# --------------------------------------------------------------------------------------------
POLICY_HAND = "xhand"
POLICY_TRIALS = 20
POLICY_COLLECTOR = "kinesthetic"
POLICY_TASKS: tuple[str, ...] = (
    "bottle_picking",
    "cup_picking",
    "egg_picking",
    "cap_twisting",
    "nut_tightening",
    "peg_insertion",
    "charger_plugging",
    "toothpaste_squeezing",
    "syringe_pressing",
)
VARIANT_LABELS: dict[str, str] = {
    "full": "KineDex (full)",
    "no_force_control": "w/o force control",
    "no_tactile": "w/o tactile input",
    "no_inpainting": "w/o inpainting",
}
POLICY_SUCCESS: dict[str, dict[str, int]] = {
    "full": dict(zip(POLICY_TASKS, (17, 20, 17, 15, 16, 15, 12, 9, 13))),
    "no_force_control": dict(zip(POLICY_TASKS, (0, 16, 5, 2, 7, 0, 0, 0, 0))),
    "no_tactile": dict(zip(POLICY_TASKS, (15, 17, 18, 10, 12, 16, 10, 3, 8))),
    "no_inpainting": dict(zip(POLICY_TASKS, (0, 0, 0, 0, 0, 0, 0, 0, 0))),
}

ALL_TASKS: tuple[str, ...] = POLICY_TASKS  # every collection task is also a policy task

_COLLECTOR_ALIASES = {
    "kinesthetic": "kinesthetic",
    "kinesthetic_teaching": "kinesthetic",
    "hand_over_hand": "kinesthetic",
    "teleop": "teleop",
    "teleoperation": "teleop",
    "vr_teleop": "teleop",
    "vr": "teleop",
}


def paper_collector(name: str) -> str | None:
    """The paper's collector name for ``name`` (``None`` for plugins the paper did not test)."""
    return _COLLECTOR_ALIASES.get(str(name).strip().lower())


def paper_collection(task: str, collector: str) -> int | None:
    """Paper successes (of ``COLLECTION_TRIALS``) for a collection cell, or ``None``."""
    c = paper_collector(collector)
    return COLLECTION_SUCCESS.get(c, {}).get(task) if c else None


def paper_policy(task: str, variant: str) -> int | None:
    """Paper successes (of ``POLICY_TRIALS``) for a policy task × variant cell, or ``None``."""
    return POLICY_SUCCESS.get(variant, {}).get(task)


def paper_time_ratio(task: str) -> PaperRatio | None:
    return COLLECTION_TIME_RATIO.get(task)


def task_order_key(task: str) -> tuple[int, str]:
    """Sort key putting tasks in the paper's order, unknown tasks after them alphabetically."""
    return (ALL_TASKS.index(task), "") if task in ALL_TASKS else (len(ALL_TASKS), task)


def as_dict() -> dict:
    """Every paper number, JSON-serialisable (embedded in ``summary.json``)."""
    return {
        "source": SOURCE_LONG,
        "collection": {
            "hand": COLLECTION_HAND,
            "trials": COLLECTION_TRIALS,
            "successes": COLLECTION_SUCCESS,
            "time_ratio_kinesthetic_over_teleop": {t: r.to_dict() for t, r in COLLECTION_TIME_RATIO.items()},
        },
        "policy": {
            "hand": POLICY_HAND,
            "trials": POLICY_TRIALS,
            "collector": POLICY_COLLECTOR,
            "successes": POLICY_SUCCESS,
        },
    }
