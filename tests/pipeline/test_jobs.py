"""Job keys and the atomic commit of ``run_job`` (in this process)."""

from __future__ import annotations

import sys

import pytest

from benchmark.app.pipeline.jobs import STAGES, Job, JobStore, assign_keys, load_stage, run_job, stage_source

ds = sys.modules["kinedex_pipeline_test_stages"]


def _keys(jobs):
    return {j.id: j.key for j in assign_keys(jobs).values()}


def test_same_params_same_key_and_param_order_does_not_matter(tmp_path):
    k1 = _keys([Job("a", "t_value", {"x": 1, "y": [1, 2.0]})])
    k2 = _keys([Job("a", "t_value", {"y": [1, 2], "x": 1.0})])
    assert k1 == k2 and len(k1["a"]) == 20


def test_changed_param_or_dependency_changes_keys_tags_do_not(tmp_path):
    base = _keys(ds.diamond(tmp_path))
    changed = [ds.job("a", tmp_path, 1.0), ds.job("b", tmp_path, 99, ("a",), meet=""),
               ds.job("c", tmp_path, 3, ("a",), meet=""), ds.job("d", tmp_path, 4, ("b", "c"))]
    ch = _keys(changed)
    assert ch["a"] == base["a"] and ch["c"] == base["c"]
    assert ch["b"] != base["b"], "a changed parameter changes the key"
    assert ch["d"] != base["d"], "a changed dependency key changes the dependents' keys"
    tagged = ds.diamond(tmp_path)
    for j in tagged:
        j.key = ""
        j.tags = {"study": "whatever", "also": [{"study": "x"}]}
    assert _keys(tagged) == base, "tags are labels, not part of the key"
    other_kind = [Job("a", "t_fail", ds.job("a", tmp_path, 1).params)]
    assert _keys(other_kind)["a"] != base["a"]


def test_cycles_unknown_deps_and_duplicate_ids_raise(tmp_path):
    with pytest.raises(ValueError, match="cycle"):
        assign_keys([ds.job("a", tmp_path, deps=("b",)), ds.job("b", tmp_path, deps=("a",))])
    with pytest.raises(ValueError, match="unknown job"):
        assign_keys([ds.job("a", tmp_path, deps=("nope",))])
    with pytest.raises(ValueError, match="unique"):
        assign_keys([ds.job("a", tmp_path), ds.job("a", tmp_path, 2)])


def test_a_raising_job_commits_nothing_and_runs_again(tmp_path):
    flag = tmp_path / "flag"
    flag.touch()
    j = ds.graph(ds.job("f", tmp_path, 5, kind="t_fail", flag=str(flag)))[0]
    store = JobStore(tmp_path / "run")
    with pytest.raises(ValueError, match="boom"):
        run_job(str(tmp_path / "run"), j, {})
    assert not store.is_done(j) and not store.out_dir(j).exists()
    flag.unlink()
    assert run_job(str(tmp_path / "run"), j, {}) == {"value": 5}
    assert ds.started(tmp_path) == ["f", "f"], "the rerun ran the function again"
    assert store.is_done(j) and not store.work_dir(j).exists()
    assert store.result(j)["result"] == {"value": 5} and (store.out_dir(j) / "partial.txt").exists()
    assert run_job(str(tmp_path / "run"), j, {}) == {"value": 5}
    assert ds.started(tmp_path) == ["f", "f"], "a committed job is not run again"


def test_a_work_folder_left_by_a_killed_job_is_reused_and_the_job_completes(tmp_path):
    j = ds.graph(ds.job("k", tmp_path, 7, kind="t_die_once", marker=str(tmp_path / "marker")))[0]
    (tmp_path / "marker").touch()   # the kill already happened: what it left behind is below
    store = JobStore(tmp_path / "run")
    work = store.work_dir(j)
    work.mkdir(parents=True)
    (work / "partial.txt").write_text("half done")
    (work / "result.json.tmp").write_text("{trunc")       # killed in the middle of a commit
    r = run_job(str(tmp_path / "run"), j, {})
    assert r["resumed"] is True and r["value"] == 7
    assert store.is_done(j) and not work.exists()
    assert store.result(j)["key"] == j.key


def test_stages_are_found_from_their_source_file(tmp_path):
    src = stage_source("t_value")
    assert src[0] == "kinedex_pipeline_test_stages" and src[1].endswith("dummy_stages.py")
    mod = tmp_path / "my_stage_file.py"
    mod.write_text("from benchmark.app.pipeline.jobs import stage\n\n@stage('t_from_file')\n"
                   "def f(params, inputs, work):\n    return {'ok': 1}\n")
    try:
        fn = load_stage("t_from_file", ("not_importable_by_this_name", str(mod)))
        assert fn({}, {}, tmp_path) == {"ok": 1}
        with pytest.raises(KeyError, match="no stage registered for job kind 't_nowhere'"):
            load_stage("t_nowhere")
    finally:
        STAGES.pop("t_from_file", None)
        sys.modules.pop("not_importable_by_this_name", None)
