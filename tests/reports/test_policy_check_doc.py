"""policy-check runs as a docs page: every number comes from the runs' results.json."""

import json

from reports.policy_check_doc import policy_check_markdown


def _result(successes, noise=0.0, sets=()):
    ev = lambda k: {"successes": k, "trials": 20, "failures": {"tipped": 20 - k} if k < 20 else {}}  # noqa: E731
    return {"args": {"task": "bottle_picking", "obs_mode": "state", "epochs": 30, "steps": None, "demo_noise": noise,
                     "demo_noise_contact": 0.0, "set": list(sets)},
            "command": "kinedex-bench policy-check --obs-mode state", "demos": {"successes": 100},
            "config": {"relative_actions": True, "proprio_noise": 0.0, "use_tactile": True, "execution": "receding"},
            "train": {"steps": 4110, "cpu_s": 900.0},
            "eval": {"trained": ev(successes), "untrained": ev(0), "trained_no_force_control": ev(3)},
            "force_tracking": {"trained": {"aggregate": {"thumb": {"r_mean": 0.81}}},
                               "trained_no_force_control": {"aggregate": {"thumb": {"r_mean": 0.05}}}},
            "provenance": {"git_commit": "abcdef0123456", "git_dirty": False,
                           "versions": {"mujoco": "4.0.1", "torch": "2.13.0+cpu", "numpy": "2.3.5"}},
            "wall_s": 1500.0}


def test_each_run_is_a_row_with_its_command_and_versions(tmp_path):
    paths = []
    sets = ('execution="receding"', "tactile_channels=[16,32]")
    for i, (k, noise) in enumerate(((17, 0.005), (4, 0.0))):
        p = tmp_path / f"run{i}" / "results.json"
        p.parent.mkdir()
        p.write_text(json.dumps(_result(k, noise, sets if i == 0 else ())))
        paths.append(p)
    md = policy_check_markdown(paths)
    rows = [ln for ln in md.splitlines() if ln.startswith("| bottle_picking")]
    assert len(rows) == 2
    assert "100 oracle, DART 5 mm reach / 0 mm contact" in rows[0] and "| 17/20 (3 tipped) |" in rows[0]
    assert "| 0/20 (20 tipped) |" in rows[0]
    assert "receding execution, relative actions, tactile_channels [16,32] |" in rows[0]
    assert "15.0 CPU-min" in rows[0] and "0.81 / 0.05" in rows[0]
    assert "| 4/20 (16 tipped) |" in rows[1] and "DART" not in rows[1]
    assert md.count("commit abcdef0123") == 2 and "mujoco 4.0.1" in md and str(paths[0]) in md
