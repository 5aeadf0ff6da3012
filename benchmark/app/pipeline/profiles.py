"""Profiles: one object decides every count and size of a benchmark run. Profiles are data.

* ``smoke`` — CI: one task per study, a couple of attempts, a tiny network, a few minutes.
* ``quick`` — ``make bench``: every task, every collector, every variant at reduced counts, sized
  for a 2-core laptop (see the README for the measured wall time).
* ``collection`` — the collection study alone, at the paper's 20 attempts per task and collector
  (Inspire, 48x64 frames): the collection table, where the time goes, and the factor attribution
  on all five tasks (seeds 0-9) (``kinedex-bench bench --profile collection``; ``results-doc`` fills
  ``docs/results_collection.md`` from it). No policy is trained.
* ``demos`` — kinesthetic XHand attempts on all nine tasks (seeds 0-19, 48x64): what the policy
  study's demonstrations succeed and cost (``docs/results_demos.md``); ``demos_unseen`` the same on
  seeds 40000-40019, which no mechanism was traced on; ``demos_inspire`` the Inspire on the four
  tasks beyond the collection five.
* ``state`` — the state-mode self-check: policies on privileged state from oracle demos.
* ``paper`` — the paper's counts: 20 collection attempts, ~100 demos per task (150 for toothpaste
  and syringe), 500 epochs, 20 evaluation trials, 240x320 frames, ResNet-18 encoders; for a GPU
  or a cluster.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from benchmark.registry import Registry
from policies.variants import BUILTIN_VARIANTS

NINE_TASKS = ("bottle_picking", "cup_picking", "egg_picking", "cap_twisting", "nut_tightening", "peg_insertion",
              "charger_plugging", "toothpaste_squeezing", "syringe_pressing")
COLLECTION_TASKS = ("bottle_picking", "cup_picking", "cap_twisting", "charger_plugging", "syringe_pressing")
#: the tasks beyond the paper's collection five (the policy study's other four)
BEYOND_COLLECTION = tuple(t for t in NINE_TASKS if t not in COLLECTION_TASKS)
VARIANTS = BUILTIN_VARIANTS     # every built-in variant (policies.variants)


@dataclass(frozen=True)
class SweepSpec:
    task: str = "bottle_picking"
    hand: str = "inspire"
    collector: str = "teleop"
    param: str = "operator.video_delay_ms"
    values: tuple = (0, 100, 200, 400)
    attempts: int = 5


@dataclass(frozen=True)
class Profile:
    name: str
    # 1. collection comparison (Inspire hand)
    collection_tasks: tuple[str, ...] = COLLECTION_TASKS
    collection_hand: str = "inspire"
    collectors: tuple[str, ...] = ("kinesthetic", "teleop")
    collection_attempts: int = 20
    # 2. policy study (XHand, kinesthetic demos)
    policy_tasks: tuple[str, ...] = NINE_TASKS
    policy_hand: str = "xhand"
    policy_collector: str = "kinesthetic"
    demos: int = 100                                   # attempts collected per task for training
    demos_by_task: dict = field(default_factory=dict)  # per-task overrides
    variants: tuple[str, ...] = VARIANTS
    eval_trials: int = 20
    eval_max_s: float | None = None                    # cap on the evaluation episode (None: task's own)
    # 2b. the state-mode self-check (XHand): the policy study's variants that apply without cameras,
    # trained on privileged-state observations (object_state) from the state collector's demos
    state_tasks: tuple[str, ...] = ()
    state_collector: str = "oracle"
    state_demos: int = 100
    #: per task, the state collector's own parameters (the oracle's DART noise, ``action_noise_m``)
    state_collector_params: dict = field(default_factory=dict)
    state_overrides: dict = field(default_factory=dict)   # on top of policy_overrides, state mode only
    # 3a. policies from teleop vs kinesthetic demos (Inspire)
    tvk_tasks: tuple[str, ...] = COLLECTION_TASKS
    tvk_collectors: tuple[str, ...] = ("kinesthetic", "teleop")
    # 3b. operator sensitivity sweep
    sweep: SweepSpec | None = field(default_factory=SweepSpec)
    # 3c. factor attribution (collection hand): teleop with each human factor ideal alone and all
    # at once, beside teleop default and kinesthetic, on the collection study's seeds
    # (benchmark.app.attribute; its default configurations are the collection study's own jobs)
    attribution_tasks: tuple[str, ...] = ()
    attribution_attempts: int | None = None            # None: collection_attempts
    # data and learning
    height: int = 240
    width: int = 320
    segmenter: str = "oracle"
    segmenter_params: dict = field(default_factory=lambda: {"dilation_px": 2, "boundary_noise_px": 1.0})
    inpainter: str = "temporal"
    quality_inpainters: tuple[str, ...] = ("telea", "temporal")
    quality_segmenters: tuple[str, ...] = ("oracle", "skin")
    quality_episodes: int = 3
    policy_preset: str = "paper"
    policy_overrides: dict = field(default_factory=dict)
    train_epochs: int | None = 500
    train_steps: int | None = None
    train_seed: int = 0
    # scheduling
    attempts_per_job: int = 5                          # collection attempts per job (parallel unit)
    trials_per_job: int = 5                            # evaluation trials per job
    eval_seed0: int = 10_000                           # evaluation seeds, paired across variants
    collect_seed0: int = 0
    #: operator parameter overrides applied to every collection job of the profile (the smoke
    #: profile caps an attempt's length so that CI stays short; quick and paper keep the defaults);
    #: ``{"operator.preset": "ideal"}`` names an operator preset, applied first (and in the job id)
    operator: dict = field(default_factory=dict)

    def attribution_n(self) -> int:
        return int(self.collection_attempts if self.attribution_attempts is None else self.attribution_attempts)

    def demos_for(self, task: str) -> int:
        return int(self.demos_by_task.get(task, self.demos))

    def replace(self, **kw) -> Profile:
        return dataclasses.replace(self, **kw)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


PROFILES: Registry[Profile] = Registry("profile")

PROFILES.register("paper", Profile(
    name="paper", demos_by_task={"toothpaste_squeezing": 150, "syringe_pressing": 150},
    sweep=SweepSpec(attempts=20, values=(0, 50, 100, 200, 400))))

# quick: sized so that the whole run fits well under an hour on 2 cores (measured: README). Its
# collection attempts equal its demos, so the teleop-vs-kinesthetic study trains on the collection
# comparison's own attempts instead of collecting again.
PROFILES.register("quick", Profile(
    name="quick", collection_attempts=6, demos=6, eval_trials=5, eval_max_s=20.0,
    height=48, width=64, policy_preset="quick",
    policy_overrides={"image_shape": (48, 64), "batch_size": 32, "warmup_steps": 30},
    train_epochs=None, train_steps=150, quality_episodes=2,
    sweep=SweepSpec(attempts=3, values=(0, 200, 400)), attempts_per_job=3, trials_per_job=5))

# collection: the collection table at the paper's 20 attempts; the attribution's six further
# teleop configurations on the first 10 of its seeds (a teleop attempt costs ~13 CPU-s at 48x64:
# the whole profile is ~1 h on 2 cores)
PROFILES.register("collection", Profile(
    name="collection", collection_attempts=20, attribution_tasks=COLLECTION_TASKS, attribution_attempts=10,
    policy_tasks=(), tvk_tasks=(), sweep=None, height=48, width=64, attempts_per_job=5))

# demos: the policy study's data source measured alone (issue 16): kinesthetic XHand attempts on
# all nine tasks, seeds 0-19, 48x64 frames: the success per task and the CPU seconds per
# successful demonstration (the collection table's "CPU s/demo"), which price the ~1000
# demonstrations the policy study trains on. No teleop, no attribution, no policy.
PROFILES.register("demos", Profile(
    name="demos", collection_tasks=NINE_TASKS, collection_hand="xhand", collectors=("kinesthetic",),
    collection_attempts=20, policy_tasks=(), tvk_tasks=(), sweep=None, height=48, width=64, attempts_per_job=5))
# demos_inspire: the same with the Inspire hand on the four tasks beyond the collection five (the
# collection profile measures the Inspire on those five)
PROFILES.register("demos_inspire", PROFILES.get("demos").replace(name="demos_inspire",
                                                                 collection_tasks=BEYOND_COLLECTION,
                                                                 collection_hand="inspire"))

# demos_unseen: the demos profile on seeds 40000-40019, which no skill or operator mechanism was
# traced on (issue 16's second bar: >= 16/20 on unseen seeds)
PROFILES.register("demos_unseen", PROFILES.get("demos").replace(name="demos_unseen", collect_seed0=40_000))

# state: the state-mode self-check alone (issue 17's first milestone), as policy-check measures it
# (docs/policy_check.md): bottle, cup and egg picking from 100 oracle attempts each with DART noise,
# per task the largest of 5/3/2/1/0 mm, before and after the hand's first contact, at which the
# oracle still succeeds (collectors.base.OracleCollector: the bottle takes 5 mm in contact, the egg
# 1 mm, the cup none); the recipe of policy-check's rows (the state mode's object offsets from the
# tcp, temporally ensembled chunks: the best of the recipes docs/policy_check.md compares over the
# three tasks), trained 48 epochs: policy-check at a913d46 gave bottle 20/20, cup 18/20 and egg
# 16/20 (17, 15 and 8 at 24 epochs), ~25 CPU-min each with the cores shared, over issue 17's 15
# CPU-min (cheaper egg recipes fell back: a batch of 64 at lr 1e-3 for 42 epochs 5/20, a tactile
# encoder half as wide for 46 epochs 8/20); full, no_force_control and
# no_tactile on 20 held-out seeds. No camera is read, so frames are 48x64 only for the clips.
STATE_RECIPE = {"image_shape": (48, 64), "batch_size": 32, "lr": 5e-4, "warmup_steps": 200, "num_epochs": 48,
                "execution": "ensemble", "tactile_channels": (16, 32)}
PROFILES.register("state", Profile(
    name="state", collection_tasks=(), collectors=(), policy_tasks=(), tvk_tasks=(), sweep=None,
    state_tasks=("bottle_picking", "cup_picking", "egg_picking"), state_demos=100,
    state_collector_params={
        "bottle_picking": {"action_noise_m": 0.005, "action_noise_contact_m": 0.005},
        "cup_picking": {"action_noise_m": 0.002, "action_noise_contact_m": 0.0},
        "egg_picking": {"action_noise_m": 0.003, "action_noise_contact_m": 0.001}},
    height=48, width=64, policy_preset="quick", policy_overrides=STATE_RECIPE, train_epochs=None, train_steps=None,
    eval_trials=20, trials_per_job=10, attempts_per_job=25))

PROFILES.register("smoke", Profile(
    name="smoke", collection_tasks=("bottle_picking",), collection_attempts=2,
    policy_tasks=("bottle_picking",), demos=2, eval_trials=1, eval_max_s=3.0,
    tvk_tasks=("bottle_picking",), sweep=SweepSpec(attempts=1, values=(0, 400)),
    state_tasks=("bottle_picking",), state_demos=2,
    state_collector_params={"bottle_picking": {"action_noise_m": 0.005, "action_noise_contact_m": 0.005}},
    height=32, width=48, policy_preset="tiny", policy_overrides={"image_shape": (32, 48)},
    train_epochs=None, train_steps=2, quality_episodes=1, attempts_per_job=2, trials_per_job=1,
    operator={"operator.give_up_s": 20.0}))


def get_profile(name: str) -> Profile:
    return PROFILES.get(name)
