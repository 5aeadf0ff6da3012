"""ACT-style temporal ensembling of overlapping action chunks.

At time t, let the chunks still held be the last ``k`` (default 8) predicted chunks that cover t,
ordered **oldest first**, i = 0 (oldest) ... n - 1 (newest), chunk i made at time s_i <= t with
``a_i = chunk_i[t - s_i]`` (chunks only cover ``t - s_i < H``). The executed action is

    a_t = sum_i w_i a_i / sum_i w_i,    w_i = exp(-m * i),    m = 0.01 by default

exactly as in ACT (Zhao et al. 2023, ``exp_weights = np.exp(-k * np.arange(n))`` over
predictions sorted by time of prediction): with m > 0 the *older* predictions weigh slightly more,
which smooths the motion; m < 0 favours new observations; m = 0 is a plain mean. KineDex quotes an
"adaptation rate of -0.01": that is the exponent written as w_i = exp(r * i) with r = -0.01, i.e.
r = -m, the same weights as m = 0.01 here. ``TemporalEnsembler.from_adaptation_rate(-0.01)``
builds it from that number.
"""

from __future__ import annotations

from collections import deque

import numpy as np


class TemporalEnsembler:
    def __init__(self, k: int = 8, m: float = 0.01):
        if k < 1:
            raise ValueError("k must be >= 1")
        self.k, self.m = k, float(m)
        self.reset()

    @classmethod
    def from_adaptation_rate(cls, rate: float = -0.01, k: int = 8) -> TemporalEnsembler:
        """``rate`` is the exponent per index, w_i = exp(rate * i), i = 0 oldest: m = -rate."""
        return cls(k=k, m=-rate)

    def reset(self) -> None:
        self.t = 0
        self._chunks: deque[tuple[int, np.ndarray]] = deque(maxlen=self.k)

    def add(self, chunk: np.ndarray, t: int | None = None) -> None:
        """Record a (H, A) chunk predicted at time ``t`` (default: the current time)."""
        chunk = np.asarray(chunk, dtype=np.float64)
        if chunk.ndim != 2:
            raise ValueError(f"chunk must be (H, A), got {chunk.shape}")
        self._chunks.append((self.t if t is None else int(t), chunk))

    def weights(self, n: int) -> np.ndarray:
        """Normalised weights of n predictions, index 0 = oldest."""
        w = np.exp(-self.m * np.arange(n))
        return w / w.sum()

    def action(self, t: int | None = None) -> np.ndarray:
        """The ensembled (A,) action for time ``t`` (default: the current time)."""
        t = self.t if t is None else int(t)
        preds = [c[t - s] for s, c in self._chunks if 0 <= t - s < len(c)]  # deque order = oldest first
        if not preds:
            raise RuntimeError(f"no chunk covers time step {t}")
        return (self.weights(len(preds))[:, None] * np.stack(preds)).sum(0).astype(np.float32)

    def step(self, chunk: np.ndarray) -> np.ndarray:
        """Add the chunk predicted now, return the action for now, advance time by one step."""
        self.add(chunk)
        a = self.action()
        self.t += 1
        return a
