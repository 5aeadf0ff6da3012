"""The job graph a profile produces: coverage of every task / collector / variant, shared work
done once, and ``--only`` restricting it to a stage and its inputs."""

import pytest

from benchmark.app.pipeline.plan import STAGE_KINDS, build_plan, restrict
from benchmark.app.pipeline.profiles import NINE_TASKS, VARIANTS, get_profile


def _ids(plan, kind):
    return [j.id for j in plan.jobs if j.kind == kind]


def test_quick_plan_covers_every_task_collector_and_variant():
    plan = build_plan(get_profile("quick"))
    evals = _ids(plan, "eval")
    for task in NINE_TASKS:
        for v in VARIANTS:
            assert any(f"/policy/{task}/xhand/kinesthetic/{v}/" in e for e in evals), (task, v)
    collects = _ids(plan, "collect")
    for c in ("kinesthetic", "teleop"):
        assert any(f"/inspire/{c}/" in j for j in collects)
    assert len({j.key for j in plan.jobs}) == len(plan.jobs), "one key per job"
    # no_force_control reuses full's checkpoint: three trainings per policy-study task
    assert sum(f"/{NINE_TASKS[0]}/xhand/" in t for t in _ids(plan, "train")) == 3


def test_quick_teleop_vs_kinesthetic_trains_on_the_collection_comparison_attempts():
    p = get_profile("quick")
    plan = build_plan(p)
    tvk_demos = [j for j in plan.jobs if j.kind == "collect" and "/inspire/" in j.id
                 and any(t.get("study") == "demos" for t in [j.tags, *j.tags.get("also", [])])]
    assert tvk_demos and all(j.tags.get("study") == "collection" for j in tvk_demos), "collected once, used twice"


def test_restrict_keeps_a_stage_and_its_inputs_only():
    plan = build_plan(get_profile("smoke"))
    only_collect = restrict(plan, ["collect"])
    assert {j.kind for j in only_collect.jobs} == {"collect"} and len(only_collect.jobs) == len(_ids(plan, "collect"))
    upto_train = restrict(plan, ["train"])
    assert {j.kind for j in upto_train.jobs} == {"collect", "preprocess", "train"}
    assert {j.key for j in upto_train.jobs} <= {j.key for j in plan.jobs}, "same keys: outputs are shared"
    with pytest.raises(ValueError, match="valid stages: " + ", ".join(STAGE_KINDS)):
        restrict(plan, ["colect"])


def test_inpainting_quality_measures_the_segmenter_preprocessing_uses():
    p = get_profile("quick")
    quality = [j for j in build_plan(p).jobs if j.kind == "quality"]
    prep = [j for j in build_plan(p).jobs if j.kind == "preprocess"]
    assert quality and all(j.params["segmenter_params"][p.segmenter] == prep[0].params["segmenter_params"]
                           for j in quality)


def test_the_state_self_check_trains_the_variants_that_apply_without_cameras():
    p = get_profile("smoke")
    assert p.state_tasks, "CI exercises the state mode end to end"
    plan = build_plan(p)
    state_trains = [j for j in plan.jobs if j.kind == "train" and j.params["obs_mode"] == "state"]
    assert state_trains and all(j.id.endswith("/state") and "/oracle/" in j.id for j in state_trains)
    assert {j.params["variant"] for j in state_trains} == {"full", "no_tactile"}   # no frames to inpaint
    evals = {j.params["variant"] for j in plan.jobs if j.kind == "eval" and j.tags["study"] == "policy_state"}
    assert evals == {"full", "no_force_control", "no_tactile"}
    assert plan.expected["studies"]["policy_state"]["variants"] == ["full", "no_force_control", "no_tactile"]
    rgb = [j for j in plan.jobs if j.kind == "train" and j.params["obs_mode"] == "rgb"]
    assert rgb and {j.key for j in rgb}.isdisjoint({j.key for j in state_trains})
    assert "policy_state" not in build_plan(get_profile("quick")).expected["studies"]


def test_the_state_profile_collects_oracle_demos_with_its_dart_noise_per_task():
    p = get_profile("state")
    plan = build_plan(p)
    collects = [j for j in plan.jobs if j.kind == "collect"]
    assert {j.params["task"] for j in collects} == set(p.state_tasks) and not p.collection_tasks
    for j in collects:
        params = p.state_collector_params[j.params["task"]]
        assert j.params["collector_params"] == params
        assert f"/oracle[action_noise_contact_m={params['action_noise_contact_m']}," \
               f"action_noise_m={params['action_noise_m']}]/" in j.id     # the id names what differs
    assert sum(len(j.params["seeds"]) for j in collects) == p.state_demos * len(p.state_tasks)
    # the stage builds the collector those parameters describe
    from collectors import make_collector

    c = make_collector(collects[0].params["collector"], collects[0].params["operator"],
                       **collects[0].params["collector_params"])
    assert c.params["action_noise_m"] == collects[0].params["collector_params"]["action_noise_m"]
    # without collector parameters a job's key is what it was, so existing runs stay reusable
    assert all("collector_params" not in j.params for j in build_plan(get_profile("quick")).jobs if j.kind == "collect")
    trains = [j for j in plan.jobs if j.kind == "train"]
    assert trains and all(j.params["overrides"]["num_epochs"] == p.policy_overrides["num_epochs"]
                          and j.params["epochs"] is None and j.params["steps"] is None for j in trains)


def test_the_demos_profile_collects_kinesthetic_xhand_on_the_nine_tasks_only():
    p = get_profile("demos")
    plan = build_plan(p)
    collects = [j for j in plan.jobs if j.kind == "collect"]
    assert {j.kind for j in plan.jobs} == {"collect"}, "no preprocessing, training or evaluation"
    assert {j.params["task"] for j in collects} == set(NINE_TASKS)
    assert {(j.params["hand"], j.params["collector"]) for j in collects} == {("xhand", "kinesthetic")}
    for task in NINE_TASKS:
        seeds = sorted(s for j in collects if j.params["task"] == task for s in j.params["seeds"])
        assert seeds == list(range(20))


def test_the_demos_unseen_profile_collects_the_demos_attempts_on_seeds_no_mechanism_was_traced_on():
    demos = [j for j in build_plan(get_profile("demos")).jobs if j.kind == "collect"]
    unseen = [j for j in build_plan(get_profile("demos_unseen")).jobs if j.kind == "collect"]
    assert {j.params["task"] for j in unseen} == set(NINE_TASKS)
    assert {(j.params["hand"], j.params["collector"]) for j in unseen} == {("xhand", "kinesthetic")}
    for task in NINE_TASKS:
        seeds = sorted(s for j in unseen if j.params["task"] == task for s in j.params["seeds"])
        assert seeds == list(range(40_000, 40_020))
    assert not {j.key for j in unseen} & {j.key for j in demos}


def test_the_demos_inspire_profile_collects_kinesthetic_inspire_on_the_four_tasks_beyond_the_collection_five():
    from benchmark.app.pipeline.profiles import COLLECTION_TASKS

    collects = [j for j in build_plan(get_profile("demos_inspire")).jobs if j.kind == "collect"]
    tasks = {j.params["task"] for j in collects}
    assert tasks == set(NINE_TASKS) - set(COLLECTION_TASKS) and len(tasks) == 4
    assert {(j.params["hand"], j.params["collector"]) for j in collects} == {("inspire", "kinesthetic")}
    assert all(sorted(s for j in collects if j.params["task"] == t for s in j.params["seeds"]) == list(range(20))
               for t in tasks)


def test_bench_help_names_every_registered_profile():
    import argparse

    from benchmark.app.cli import bench
    from benchmark.app.pipeline.profiles import PROFILES

    p = argparse.ArgumentParser()
    bench.add_arguments(p)
    help_text = next(a.help for a in p._actions if "--profile" in a.option_strings)
    assert all(name in help_text for name in PROFILES.names())
