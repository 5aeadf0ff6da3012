"""The benchmark as a job graph, built from a profile (pure data in, jobs out).

1. collection comparison: kinesthetic vs teleop (and plugins) with the Inspire hand;
2. policy study: kinesthetic XHand demos -> preprocess -> train full / no_tactile / no_inpainting
   -> evaluate every variant (no_force_control reuses full's checkpoint) on paired seeds; and the
   state-mode self-check (study ``policy_state``): the same from privileged state, oracle demos;
3. policies trained on teleop vs kinesthetic demos (Inspire), an operator sensitivity sweep, and
   the factor attribution of the collection gap (one ``attribute`` job per task over the collect
   jobs of its configurations).
Identical work (same task, hand, collector, operator, seeds) is one job, whichever study asks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from policies.variants import get_variant

from .jobs import Job, assign_keys
from .profiles import Profile


def _blocks(n: int, size: int, seed0: int = 0) -> list[list[int]]:
    """Seeds seed0 .. seed0+n-1 in aligned blocks of ``size`` (so that runs with different counts
    share their common blocks)."""
    return [list(range(seed0 + b, seed0 + min(b + size, n))) for b in range(0, n, size)]


@dataclass
class Plan:
    profile: Profile
    jobs: list[Job] = field(default_factory=list)
    expected: dict = field(default_factory=dict)

    def add(self, job: Job) -> str:
        for j in self.jobs:
            if j.id == job.id:
                j.tags.setdefault("also", []).append(job.tags)
                return j.id
        self.jobs.append(job)
        return job.id


def _collect(plan: Plan, task, hand, collector, n, operator=None, tags=None, collector_params=None) -> list[str]:
    """Collect jobs of ``n`` attempts in blocks; ``collector_params`` are the collector's own
    parameters (e.g. the oracle's ``action_noise_m``), named in the job id beside the collector."""
    p = plan.profile
    ids = []
    op = {**p.operator, **(operator or {})}
    op_id = ",".join(f"{k}={v}" for k, v in sorted(op.items()))
    cp = dict(collector_params or {})
    c_id = collector + (f"[{','.join(f'{k}={v}' for k, v in sorted(cp.items()))}]" if cp else "")
    for seeds in _blocks(n, p.attempts_per_job, p.collect_seed0):
        jid = f"collect/{task}/{hand}/{c_id}/{op_id or 'default'}/{seeds[0]}-{seeds[-1]}"
        params = {"task": task, "hand": hand, "collector": collector, "operator": op, "seeds": seeds,
                  "height": p.height, "width": p.width, **({"collector_params": cp} if cp else {})}
        ids.append(plan.add(Job(jid, "collect", params, tags=dict(tags or {}))))
    return ids


def _preprocess(plan: Plan, deps: list[str], task, hand, collector) -> str:
    p = plan.profile
    return plan.add(Job(f"preprocess/{task}/{hand}/{collector}", "preprocess",
                        {"segmenter": p.segmenter, "segmenter_params": p.segmenter_params, "inpainter": p.inpainter},
                        tuple(deps)))


def _train(plan: Plan, prep: str, task, hand, collector, variant, obs_mode: str = "rgb") -> str:
    p = plan.profile
    overrides = {**p.policy_overrides, **(p.state_overrides if obs_mode == "state" else {})}
    params = {"variant": variant, "preset": p.policy_preset, "obs_mode": obs_mode, "overrides": overrides,
              "steps": p.train_steps, "epochs": p.train_epochs, "seed": p.train_seed}
    suffix = "" if obs_mode == "rgb" else f"/{obs_mode}"
    return plan.add(Job(f"train/{task}/{hand}/{collector}/{variant}{suffix}", "train", params, (prep,),
                        resources={"cpu": 1, "gpu": 1}))


def _eval(plan: Plan, train_id: str, task, hand, collector, variant, study) -> list[str]:
    p = plan.profile
    ids = []
    for seeds in _blocks(p.eval_trials, p.trials_per_job, p.eval_seed0):
        jid = f"eval/{study}/{task}/{hand}/{collector}/{variant}/{seeds[0]}-{seeds[-1]}"
        ids.append(plan.add(Job(jid, "eval", {"variant": variant, "seeds": seeds, "max_s": p.eval_max_s,
                                              "task": task, "hand": hand, "collector": collector}, (train_id,),
                                tags={"study": study, "collector": collector})))
    return ids


def build_plan(profile: Profile, extra_collectors: tuple[str, ...] = ()) -> Plan:
    p = profile
    plan = Plan(p)
    collectors = tuple(dict.fromkeys(p.collectors + tuple(extra_collectors)))
    # 1. collection comparison
    for task in p.collection_tasks:
        for c in collectors:
            _collect(plan, task, p.collection_hand, c, p.collection_attempts, tags={"study": "collection"})
    # 2. policy study
    for task in p.policy_tasks:
        demos = _collect(plan, task, p.policy_hand, p.policy_collector, p.demos_for(task), tags={"study": "demos"})
        prep = _preprocess(plan, demos, task, p.policy_hand, p.policy_collector)
        # the profile's own segmenter is measured with the parameters preprocessing uses
        plan.add(Job(f"quality/{task}", "quality", {"task": task, "segmenters": list(p.quality_segmenters),
                                                   "segmenter_params": {p.segmenter: p.segmenter_params},
                                                   "inpainters": list(p.quality_inpainters),
                                                   "episodes": p.quality_episodes}, (demos[0],)))
        trained = {}
        for v in p.variants:
            cv = get_variant(v).checkpoint_variant
            if cv not in trained:
                trained[cv] = _train(plan, prep, task, p.policy_hand, p.policy_collector, cv)
            _eval(plan, trained[cv], task, p.policy_hand, p.policy_collector, v, "policy")
    # 2b. the state-mode self-check: the same variants (those that apply without cameras) from the
    # privileged state, on the state collector's demonstrations
    state_variants = [v for v in p.variants if get_variant(v).applies_to("state")]
    for task in p.state_tasks:
        demos = _collect(plan, task, p.policy_hand, p.state_collector, p.state_demos, tags={"study": "demos"},
                         collector_params=p.state_collector_params.get(task))
        prep = _preprocess(plan, demos, task, p.policy_hand, p.state_collector)
        trained = {}
        for v in state_variants:
            cv = get_variant(v).checkpoint_variant
            if cv not in trained:
                trained[cv] = _train(plan, prep, task, p.policy_hand, p.state_collector, cv, "state")
            _eval(plan, trained[cv], task, p.policy_hand, p.state_collector, v, "policy_state")
    # 3a. policies from teleop vs kinesthetic demos
    for task in p.tvk_tasks:
        for c in p.tvk_collectors:
            demos = _collect(plan, task, p.collection_hand, c, p.demos_for(task), tags={"study": "demos"})
            prep = _preprocess(plan, demos, task, p.collection_hand, c)
            tr = _train(plan, prep, task, p.collection_hand, c, "full")
            _eval(plan, tr, task, p.collection_hand, c, "full", "teleop_vs_kinesthetic")
    # 3b. sweep
    if p.sweep is not None:
        s = p.sweep
        for value in s.values:
            _collect(plan, s.task, s.hand, s.collector, s.attempts, operator={s.param: value},
                     tags={"study": "sweep", "param": s.param, "value": value})
    # 3c. factor attribution
    attribution = _attribution(plan)
    assign_keys(plan.jobs)
    plan.expected = {
        "studies": {
            "collection": {"tasks": list(p.collection_tasks), "collectors": list(collectors),
                           "trials_per_cell": p.collection_attempts},
            "policy": {"tasks": list(p.policy_tasks), "variants": list(p.variants),
                       "collectors": [p.policy_collector], "trials_per_cell": p.eval_trials},
            **({"policy_state": {"tasks": list(p.state_tasks), "variants": state_variants,
                                 "collectors": [p.state_collector], "trials_per_cell": p.eval_trials}}
               if p.state_tasks else {}),
            "teleop_vs_kinesthetic": {"tasks": list(p.tvk_tasks), "collectors": list(p.tvk_collectors),
                                      "variants": ["full"], "trials_per_cell": p.eval_trials},
            **({"sweep": {"tasks": [p.sweep.task], "collectors": [p.sweep.collector],
                          "params": {p.sweep.param: list(p.sweep.values)},
                          "trials_per_cell": p.sweep.attempts}} if p.sweep else {}),
            **({"attribution": {"tasks": list(p.attribution_tasks), "collectors": ["teleop", "kinesthetic"],
                                "params": {"configuration": attribution}, "trials_per_cell": p.attribution_n()}}
               if p.attribution_tasks else {}),
            "inpainting": {"tasks": list(p.policy_tasks)},
        }
    }
    return plan


def _attribution(plan: Plan) -> list[str]:
    """Per attribution task: the collect jobs of every configuration (tagged study ``attribution``,
    param ``configuration``) and the ``attribute`` job over them. Returns the configuration names."""
    from benchmark.app.attribute import configurations

    p = plan.profile
    configs = configurations()
    for task in p.attribution_tasks:
        config_of = {}
        for c in configs:
            for jid in _collect(plan, task, p.collection_hand, c.collector, p.attribution_n(), operator=c.overrides,
                                tags={"study": "attribution", "param": "configuration", "value": c.name}):
                config_of[jid] = [c.collector, c.name]
        seeds = list(range(p.collect_seed0, p.collect_seed0 + p.attribution_n()))
        plan.add(Job(f"attribute/{task}/{p.collection_hand}", "attribute",
                     {"task": task, "hand": p.collection_hand, "seeds": seeds, "height": p.height, "width": p.width,
                      "configuration_of": config_of}, tuple(config_of), tags={"study": "attribution"}))
    return list(dict.fromkeys(c.name for c in configs))


STAGE_KINDS = ("collect", "preprocess", "quality", "train", "eval", "attribute")


def restrict(plan: Plan, kinds) -> Plan:
    """The part of ``plan`` that produces the jobs of the given stage kinds: those jobs and
    everything they depend on (``--only train`` collects and preprocesses too, but evaluates nothing).
    Keys are unchanged, so the restricted run shares its outputs with the full one."""
    kinds = set(kinds)
    if not kinds <= set(STAGE_KINDS):
        raise ValueError(f"unknown stage(s) {sorted(kinds - set(STAGE_KINDS))}; valid stages: {', '.join(STAGE_KINDS)}")
    by_id = {j.id: j for j in plan.jobs}
    keep: set[str] = set()
    todo = [j.id for j in plan.jobs if j.kind in kinds]
    while todo:
        jid = todo.pop()
        if jid not in keep:
            keep.add(jid)
            todo.extend(by_id[jid].deps)
    return Plan(plan.profile, [j for j in plan.jobs if j.id in keep], plan.expected)
