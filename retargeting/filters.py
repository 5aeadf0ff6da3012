"""Output smoothing for the retargeted hand targets.

``LowPass(alpha)``: first-order exponential filter y_k = y_{k-1} + alpha (x_k - y_{k-1}); on a ramp it
lags by (1 - alpha) / alpha frames (alpha = 0.2 at 30 Hz: 4 frames, 133 ms).
``OneEuro``: the 1€ filter (Casiez, Roussel & Vogel, CHI 2012): a low-pass whose cutoff rises with
the signal's speed, so slow jitter is smoothed and fast motion is not lagged.
Both take arrays of any fixed shape; the first call passes its input through.
"""

from __future__ import annotations

import numpy as np


class LowPass:
    def __init__(self, alpha: float):
        if not 0.0 < alpha <= 1.0:
            raise ValueError(f"alpha must be in (0, 1], got {alpha}")
        self.alpha = float(alpha)
        self.y: np.ndarray | None = None

    def reset(self) -> None:
        self.y = None

    def lag_frames(self) -> float:
        """Steady-state lag on a ramp input, frames."""
        return (1.0 - self.alpha) / self.alpha

    def __call__(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        self.y = x.copy() if self.y is None else self.y + self.alpha * (x - self.y)
        return self.y.copy()


def _alpha(cutoff_hz, dt: float):
    tau = 1.0 / (2.0 * np.pi * cutoff_hz)
    return 1.0 / (1.0 + tau / dt)


class OneEuro:
    """1€ filter at a fixed rate. ``min_cutoff`` (Hz): cutoff at rest; ``beta`` (s/unit): cutoff
    increase per unit of speed; ``d_cutoff`` (Hz): cutoff of the speed estimate."""

    def __init__(self, rate_hz: float, min_cutoff: float = 1.0, beta: float = 0.5, d_cutoff: float = 1.0):
        self.dt = 1.0 / rate_hz
        self.min_cutoff, self.beta, self.d_cutoff = float(min_cutoff), float(beta), float(d_cutoff)
        self.reset()

    def reset(self) -> None:
        self.y: np.ndarray | None = None
        self.dy: np.ndarray | None = None

    def __call__(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self.y is None:
            self.y, self.dy = x.copy(), np.zeros_like(x)
            return self.y.copy()
        dx = (x - self.y) / self.dt
        self.dy = self.dy + _alpha(self.d_cutoff, self.dt) * (dx - self.dy)
        a = _alpha(self.min_cutoff + self.beta * np.abs(self.dy), self.dt)
        self.y = self.y + a * (x - self.y)
        return self.y.copy()


__all__ = ["LowPass", "OneEuro"]
