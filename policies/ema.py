"""Exponential moving average of model weights with Diffusion Policy's power-law warm-up.

decay(step) = clamp(1 - (1 + s / inv_gamma) ** -power, min_decay, max_decay),
s = step - update_after_step - 1 (decay 0, i.e. a plain copy, while s <= 0). With power 0.75 the
decay is ~0.99 after 1e3 steps and ~0.999 after 1e4 (Diffusion Policy's ``EMAModel`` defaults).
"""

from __future__ import annotations

import copy

import torch
from torch import nn


class EMA:
    def __init__(
        self,
        model: nn.Module,
        power: float = 0.75,
        inv_gamma: float = 1.0,
        min_decay: float = 0.0,
        max_decay: float = 0.9999,
        update_after_step: int = 0,
    ):
        self.model = copy.deepcopy(model).eval().requires_grad_(False)
        self.power, self.inv_gamma = power, inv_gamma
        self.min_decay, self.max_decay = min_decay, max_decay
        self.update_after_step = update_after_step
        self.optimization_step = 0
        self.decay = 0.0

    def get_decay(self, step: int) -> float:
        s = step - self.update_after_step - 1
        if s <= 0:
            return 0.0
        value = 1 - (1 + s / self.inv_gamma) ** -self.power
        return max(self.min_decay, min(value, self.max_decay))

    @torch.no_grad()
    def step(self, model: nn.Module) -> None:
        """Blend ``model``'s current weights in; buffers (and frozen params) are copied."""
        self.decay = self.get_decay(self.optimization_step)
        ema_params = dict(self.model.named_parameters())
        for name, p in model.named_parameters():
            e = ema_params[name]
            if p.requires_grad:
                e.mul_(self.decay).add_(p.detach(), alpha=1 - self.decay)
            else:
                e.copy_(p)
        ema_bufs = dict(self.model.named_buffers())
        for name, b in model.named_buffers():
            ema_bufs[name].copy_(b)
        self.optimization_step += 1

    def state_dict(self) -> dict:
        return {
            "model": self.model.state_dict(),
            "optimization_step": self.optimization_step,
            "decay": self.decay,
        }

    def load_state_dict(self, state: dict) -> None:
        self.model.load_state_dict(state["model"])
        self.optimization_step = int(state["optimization_step"])
        self.decay = float(state["decay"])
