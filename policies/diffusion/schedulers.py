"""DDPM noise schedule for training and DDIM sampling for inference, in plain torch.

No external scheduler library (e.g. ``diffusers``) is used: the two operations Diffusion Policy
needs - ``add_noise`` (forward process, training) and a deterministic DDIM step (inference, 16 of
100 steps) - are ~60 lines, whereas the library would add a heavy dependency tree (and its version
churn) to a benchmark that must install offline next to a pinned torch. The maths matches
``diffusers``' ``DDPMScheduler``/``DDIMScheduler`` with ``beta_schedule="squaredcos_cap_v2"``,
``prediction_type="epsilon"`` or ``"sample"``, ``clip_sample=True``, ``set_alpha_to_one=True``, ``steps_offset=0``,
``timestep_spacing="leading"`` and ``eta=0``; ``tests/policies/test_schedulers_reference.py`` checks it
against diffusers 0.43 (a test-only dependency) to float tolerance: betas, ``add_noise`` and whole
DDIM trajectories for both prediction types, with and without clipping. Ours stays because it is
the same maths, needs nothing at run time, and a step at batch 1 takes ~30 us against diffusers'
~146 us (one thread, median of 5 x 2000): noise next to a ~3 ms denoiser call either way.
"""

from __future__ import annotations

import math

import torch


def squaredcos_cap_v2_betas(num_timesteps: int, max_beta: float = 0.999) -> torch.Tensor:
    """Nichol & Dhariwal's cosine schedule: alpha_bar(t) = cos^2((t + 0.008) / 1.008 * pi / 2)."""

    def alpha_bar(t: float) -> float:
        return math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2

    betas = [
        min(1 - alpha_bar((i + 1) / num_timesteps) / alpha_bar(i / num_timesteps), max_beta)
        for i in range(num_timesteps)
    ]
    return torch.tensor(betas, dtype=torch.float64)


PREDICTION_TYPES = ("epsilon", "sample")


class DDIMScheduler:
    """Training-time noising (DDPM forward process) and DDIM reverse steps.

    ``prediction_type``: what the network predicts - ``"epsilon"`` (the noise, Diffusion Policy's
    default) or ``"sample"`` (the clean chunk x0, DP's other option). They differ in how the loss
    weighs noise levels: an epsilon error at step t is an x0 error scaled by sqrt(abar/(1-abar)),
    so at the high-noise steps that choose the mode (abar_90 = 0.024) the conditioning earns an
    epsilon model ~40x less loss than a sample model.
    """

    def __init__(
        self,
        num_train_timesteps: int = 100,
        beta_schedule: str = "squaredcos_cap_v2",
        clip_sample: bool = True,
        clip_sample_range: float = 1.0,
        prediction_type: str = "epsilon",
    ):
        if prediction_type not in PREDICTION_TYPES:
            raise ValueError(f"prediction_type must be one of {PREDICTION_TYPES}, got {prediction_type!r}")
        self.prediction_type = prediction_type
        if beta_schedule != "squaredcos_cap_v2":
            raise ValueError(f"only 'squaredcos_cap_v2' is implemented, got {beta_schedule!r}")
        self.num_train_timesteps = num_train_timesteps
        self.clip_sample, self.clip_sample_range = clip_sample, clip_sample_range
        self.betas = squaredcos_cap_v2_betas(num_train_timesteps)
        self.alphas_cumprod = torch.cumprod(1.0 - self.betas, dim=0)  # float64, (T,)
        self.timesteps = torch.arange(num_train_timesteps - 1, -1, -1)
        self.num_inference_steps = num_train_timesteps

    def add_noise(self, x0: torch.Tensor, noise: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """q(x_t | x_0) = sqrt(abar_t) x0 + sqrt(1 - abar_t) noise; ``t`` (B,) long, x0 (B, ...)."""
        abar = self.alphas_cumprod.to(x0.device)[t].to(x0.dtype)
        abar = abar.reshape(-1, *([1] * (x0.ndim - 1)))
        return abar.sqrt() * x0 + (1 - abar).sqrt() * noise

    def set_timesteps(self, num_inference_steps: int) -> torch.Tensor:
        """Every (T // n)-th step, descending ("leading" spacing): 16 of 100 -> 90, 84, ..., 6, 0."""
        if not 1 <= num_inference_steps <= self.num_train_timesteps:
            raise ValueError("need 1 <= num_inference_steps <= num_train_timesteps")
        self.num_inference_steps = num_inference_steps
        ratio = self.num_train_timesteps // num_inference_steps
        self.timesteps = torch.arange(num_inference_steps - 1, -1, -1) * ratio
        return self.timesteps

    def target(self, x0: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        """What the network is trained to output for ``x0`` noised with ``noise``."""
        return noise if self.prediction_type == "epsilon" else x0

    def step(self, pred: torch.Tensor, t: int, x_t: torch.Tensor) -> torch.Tensor:
        """One deterministic DDIM step x_t -> x_{t - T/n} given the network output ``pred``
        (noise or clean sample, per ``prediction_type``)."""
        t = int(t)
        prev_t = t - self.num_train_timesteps // self.num_inference_steps
        abar_t = float(self.alphas_cumprod[t])
        abar_prev = float(self.alphas_cumprod[prev_t]) if prev_t >= 0 else 1.0
        if self.prediction_type == "epsilon":
            eps, x0 = pred, (x_t - math.sqrt(1 - abar_t) * pred) / math.sqrt(abar_t)
        else:  # as diffusers: the direction uses the noise implied by the unclipped sample
            x0, eps = pred, (x_t - math.sqrt(abar_t) * pred) / math.sqrt(1 - abar_t)
        if self.clip_sample:
            x0 = x0.clamp(-self.clip_sample_range, self.clip_sample_range)
        return math.sqrt(abar_prev) * x0 + math.sqrt(1 - abar_prev) * eps
