"""``kinedex-bench collect`` and ``sweep``: one JSON summary, resuming skips recorded seeds,
operator overrides are applied and refused when unknown, the sweep writes its csv and png."""

import json

import pandas as pd

from benchmark.app.cli import main
from benchmark.dataset import EpisodeStore


def _json(capsys) -> dict:
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    return json.loads(out[0])


def test_collect_appends_resumes_and_summarises(tmp_path, capsys):
    out = tmp_path / "store"
    args = ["collect", "--task", "free_object", "--collector", "oracle", "--hand", "xhand", "--episodes", "2",
            "--out", str(out), "--height", "48", "--width", "64", "--json"]
    assert main(args) == 0
    s = _json(capsys)
    assert s["attempts"] == 2 and s["successes"] == 2 and s["failures"] == {} and s["resumed"] == 0
    assert s["median_demo_s"] > 0 and s["total_s_for_successes"] == s["mean_demo_s"] * 2
    assert main(args[:8] + ["3"] + args[9:]) == 0          # 3 episodes: seeds 0, 1 recorded already
    s = _json(capsys)
    assert s["attempts"] == 3 and s["resumed"] == 2
    store = EpisodeStore.open(out)
    assert len(store) == 3 and [m["seed"] for m in store.metas()] == [0, 1, 2]
    # the cost per success sums every stored attempt's CPU seconds, resumed ones included
    assert s["cpu_s_per_success"] == sum(m["cpu_s"] for m in store.metas()) / 3 > 0
    assert s["phase_timeouts_per_success"] is None         # the oracle logs no operator phases


def test_phase_timeouts_count_the_phases_that_ended_on_their_timeout():
    from benchmark.app.cli.collect import phase_timeouts, summarise

    log = [["approach", 0.1, 2.0, "done"], ["lift", 2.0, 10.0, "timeout"], ["carry", 10.0, 18.0, "timeout"],
           ["lower", 18.0, None, ""]]
    assert phase_timeouts({"collector_info": {"phase_log": log}}) == 2
    assert phase_timeouts({"collector_info": {}}) is None and phase_timeouts({}) is None
    rows = [{"success": True, "failure_reason": "", "duration_s": 9.0, "cpu_s": 1.0, "phase_timeouts": 2},
            {"success": True, "failure_reason": "", "duration_s": 7.0, "cpu_s": 1.0, "phase_timeouts": 0},
            {"success": False, "failure_reason": "dropped", "duration_s": 5.0, "cpu_s": 1.0, "phase_timeouts": 5}]
    assert summarise(rows)["phase_timeouts_per_success"] == 1.0     # over the successes only


def test_collect_operator_overrides(tmp_path, capsys):
    out = tmp_path / "k"
    base = ["collect", "--task", "free_object", "--collector", "kinesthetic", "--episodes", "1", "--out", str(out),
            "--height", "48", "--width", "64", "--max-demo-s", "0.5", "--json"]
    assert main(base + ["--operator.reflex_latency_ms", "50"]) == 0
    s = _json(capsys)
    assert s["failures"] == {"capped": 1}
    assert EpisodeStore.open(out).episode_meta(0)["operator"]["reflex_latency_ms"] == 50.0
    assert main(base + ["--operator.reflex_latncy_ms", "50"]) == 2
    assert "valid" in capsys.readouterr().err


def test_sweep_writes_tidy_csv_and_figure(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "--task", "free_object", "--collector", "kinesthetic", "--param",
                 "operator.reflex_latency_ms=0,100", "--episodes", "1", "--out", str(out), "--height", "48",
                 "--width", "64", "--max-demo-s", "0.4", "--json"]) == 0
    s = _json(capsys)
    assert set(s["values"]) == {"0", "100"}
    df = pd.read_csv(out / "sweep.csv")
    assert list(df.columns) == ["param", "value", "seed", "success", "failure_reason", "duration_s"]
    assert len(df) == 2 and set(df["param"]) == {"operator.reflex_latency_ms"}
    assert (out / "sweep.png").stat().st_size > 1000


def test_collect_operator_preset_with_overrides_on_top_is_recorded(tmp_path, capsys):
    out = tmp_path / "t"
    base = ["collect", "--task", "free_object", "--collector", "teleop", "--episodes", "1", "--out", str(out),
            "--height", "48", "--width", "64", "--max-demo-s", "0.3", "--json", "--operator-preset", "ideal"]
    assert main(base + ["--operator.haptic_glove", "false"]) == 0
    assert _json(capsys)["operator_preset"] == "ideal"
    op = EpisodeStore.open(out).episode_meta(0)["operator"]
    assert op["preset_name"] == "ideal" and op["video_delay_ms"] == 0.0 and op["haptic_glove"] is False
    assert main(base[:-1] + ["perfect"]) == 2
    assert "valid operator presets: default, ideal" in capsys.readouterr().err
