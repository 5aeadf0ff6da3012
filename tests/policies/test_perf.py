import torch

from policies import perf_policy


def test_perf_policy_reports_positive_figures_and_restores_threads():
    before = torch.get_num_threads()
    res = perf_policy(repeats=2, train_steps=1, quick_batch=2, include_paper=False)
    assert torch.get_num_threads() == before
    assert res["threads"] == 1 and "paper" not in res
    quick = res["quick"]
    assert quick["infer_ms_per_chunk"] > 0 and len(quick["infer_ms_all"]) == 2
    assert quick["train_samples_per_s"] > 0 and quick["image_shape"] == [96, 128]
    assert 1e6 < quick["params"] < 20e6
