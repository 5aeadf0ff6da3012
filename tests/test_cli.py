"""The command line: list, oracle, bad input."""

import json
import subprocess
import sys


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "benchmark", *args], capture_output=True, text=True, timeout=300)


def test_list_json_is_one_object_with_the_hands():
    r = _cli("list", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= {"tasks", "hands", "collectors", "variants"}
    assert {"xhand", "inspire"} <= set(out["hands"])
    assert "free_object" in out["tasks"]


def test_oracle_json_counts_episodes():
    r = _cli("oracle", "--task", "free_object", "--episodes", "2", "--seed", "0", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["episodes"] == 2 and 0 <= out["successes"] <= 2
    assert out["successes"] + sum(out["failures"].values()) == 2


def test_unknown_task_is_a_clear_error():
    r = _cli("oracle", "--task", "no_such_task", "--json")
    assert r.returncode == 2
    assert "valid tasks" in r.stderr and "free_object" in r.stderr
    assert r.stdout == ""
