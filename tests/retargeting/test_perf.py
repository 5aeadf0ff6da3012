"""Smoke test of the perf harness, and that it skips dex-retargeting cleanly when it is absent."""

from __future__ import annotations

import sys

from retargeting import perf


def test_perf_runs_and_skips_missing_peer(monkeypatch):
    monkeypatch.setitem(sys.modules, "dex_retargeting", None)       # import now raises ImportError
    monkeypatch.setitem(sys.modules, "dex_retargeting.retargeting_config", None)
    assert perf._dex_optimizer("inspire") is None
    out = perf.perf_retargeting(n_frames=40)
    for key in ("vector.xhand", "vector.inspire", "clik.xhand", "clik.inspire"):
        assert out[key]
    row = out["reachable.inspire"]
    assert row["dex_retargeting"] is None
    assert row["ours"]["us_per_frame"] > 0 and row["ours"]["tip_vector_error_mm_mean"] < 0.05
    assert out["clik.xhand"]["pos_error_mm_mean"] < 1.0
