import math

import numpy as np
import pytest

from policies.ensembling import TemporalEnsembler


def test_identical_chunks_give_the_chunk():
    """Chunks that agree on every time step (the same trajectory, re-predicted each step) give it."""
    traj = np.random.default_rng(0).normal(size=(40, 23)).astype(np.float32)
    ens = TemporalEnsembler(k=8)
    out = [ens.step(traj[t : t + 16]) for t in range(12)]
    assert np.allclose(np.stack(out), traj[:12], atol=1e-6)
    ens.reset()  # one identical chunk every step: step 0 returns its first row
    assert np.allclose(ens.step(traj[:16]), traj[0])


def test_matches_the_formula_with_oldest_first():
    m, k = 0.01, 8
    ens = TemporalEnsembler(k=k, m=m)
    rng = np.random.default_rng(1)
    chunks = [rng.normal(size=(16, 3)) for _ in range(11)]
    for t, c in enumerate(chunks):
        got = ens.step(c)
        made = list(range(max(0, t - k + 1), t + 1))  # the last k chunks, oldest first
        preds = np.stack([chunks[s][t - s] for s in made])
        w = np.array([math.exp(-m * i) for i in range(len(made))])
        assert np.allclose(got, (w[:, None] * preds).sum(0) / w.sum(), atol=1e-6)
    # with a large m the oldest prediction dominates (i = 0 is the oldest)
    ens = TemporalEnsembler(k=8, m=50.0)
    ens.step(np.zeros((16, 1)))
    assert np.allclose(ens.step(np.ones((16, 1))), 0.0, atol=1e-6)


def test_adaptation_rate_is_minus_m():
    ens = TemporalEnsembler.from_adaptation_rate(-0.01)
    assert ens.m == pytest.approx(0.01)
    w = ens.weights(3)
    assert w[0] > w[1] > w[2] and np.isclose(w.sum(), 1.0)


def test_short_chunks_and_k_window():
    ens = TemporalEnsembler(k=2, m=0.0)
    ens.add(np.full((2, 1), 1.0), t=0)
    ens.add(np.full((2, 1), 3.0), t=1)
    ens.add(np.full((2, 1), 5.0), t=2)  # evicts the chunk made at t=0
    assert ens.action(t=2)[0] == pytest.approx(4.0)  # mean of 3 and 5
    assert ens.action(t=3)[0] == pytest.approx(5.0)  # only the newest covers t=3
    with pytest.raises(RuntimeError):
        ens.action(t=10)
