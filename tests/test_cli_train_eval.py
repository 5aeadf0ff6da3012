"""``kinedex-bench train`` then ``eval`` from the command line: a self-describing checkpoint is all
eval needs; trials run in lockstep blocks (``--batch``) and a block size does not change which
seeds are evaluated; bad variants are refused with the valid names."""

import json

import pytest

from benchmark.app.cli import main


def _json(capsys) -> dict:
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1, out
    return json.loads(out[0])


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    assert main(["collect", "--task", "free_object", "--collector", "oracle", "--hand", "xhand", "--episodes", "2",
                 "--out", str(d / "store"), "--height", "32", "--width", "48"]) == 0
    assert main(["train", "--dataset", str(d / "store"), "--variant", "full", "--profile", "smoke",
                 "--out", str(d / "ckpt"), "--steps", "2"]) == 0
    return d / "ckpt" / "last.pt"


def test_eval_reads_everything_from_the_checkpoint(checkpoint, tmp_path, capsys):
    capsys.readouterr()
    base = ["eval", "--checkpoint", str(checkpoint), "--trials", "3", "--seed", "100", "--max-s", "0.3", "--json"]
    assert main(base + ["--variant", "no_force_control", "--batch", "2", "--traces", str(tmp_path / "tr")]) == 0
    out = _json(capsys)
    assert out["task"] == "free_object" and out["variant"] == "no_force_control" and out["trials"] == 3
    assert out["seeds"] == [100, 101, 102] and 0 <= out["successes"] <= 3
    assert sum(out["failures"].values()) == 3 - out["successes"]
    assert sorted(p.name for p in (tmp_path / "tr").glob("*.npz")) == [
        f"free_object__no_force_control__{s}.npz" for s in (100, 101, 102)]


def test_eval_refuses_a_variant_of_another_checkpoint_and_unknown_variants(checkpoint, capsys):
    base = ["eval", "--checkpoint", str(checkpoint), "--trials", "1", "--max-s", "0.1"]
    assert main(base + ["--variant", "no_tactile"]) != 0
    assert "'no_tactile' is evaluated with a 'no_tactile' checkpoint" in capsys.readouterr().err
    assert main(base + ["--variant", "bogus"]) != 0
    assert "full" in capsys.readouterr().err
    assert main(base + ["--batch", "0"]) != 0


def test_actions_per_chunk_apply_to_receding_execution_within_the_chunk(checkpoint):
    from policies.evaluate import evaluate_checkpoint

    ev = evaluate_checkpoint(checkpoint, [100], execution="receding", n_action_steps=2, max_s=0.3)
    assert len(ev.runs) == 1 and ev.runs[0]["steps"] == 3
    for execution, n in (("ensemble", 2), ("receding", 0), ("receding", 17)):
        with pytest.raises(ValueError, match="receding execution, 1 to the chunk's 16"):
            evaluate_checkpoint(checkpoint, [100], execution=execution, n_action_steps=n, max_s=0.3)
