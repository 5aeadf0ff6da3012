"""Our DDPM noising and DDIM steps equal diffusers' DDPMScheduler/DDIMScheduler (the reference
Diffusion Policy's schedulers) to float tolerance: same betas, both prediction types, with and
without clipping. diffusers is a test-only dependency (the dev extra)."""

import pytest
import torch

diffusers = pytest.importorskip("diffusers")

from policies.diffusion.schedulers import DDIMScheduler  # noqa: E402

T = 100


def _hf_ddim(prediction_type, clip):
    return diffusers.DDIMScheduler(num_train_timesteps=T, beta_schedule="squaredcos_cap_v2", clip_sample=clip,
                                   clip_sample_range=1.0, set_alpha_to_one=True, steps_offset=0,
                                   prediction_type=prediction_type, timestep_spacing="leading")


def test_the_noise_schedule_and_forward_process_equal_ddpm():
    ours = DDIMScheduler(T)
    ref = diffusers.DDPMScheduler(num_train_timesteps=T, beta_schedule="squaredcos_cap_v2")
    torch.testing.assert_close(ours.betas.float(), ref.betas, rtol=1e-6, atol=1e-7)
    torch.testing.assert_close(ours.alphas_cumprod.float(), ref.alphas_cumprod, rtol=1e-6, atol=1e-7)
    g = torch.Generator().manual_seed(0)
    x0, noise = torch.randn(32, 16, 23, generator=g), torch.randn(32, 16, 23, generator=g)
    t = torch.randint(0, T, (32,), generator=g)
    torch.testing.assert_close(ours.add_noise(x0, noise, t), ref.add_noise(x0, noise, t), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("prediction_type", ["epsilon", "sample"])
@pytest.mark.parametrize("clip", [True, False])
@pytest.mark.parametrize("steps", [16, 10, 1])
def test_a_ddim_trajectory_equals_diffusers(prediction_type, clip, steps):
    ours, ref = DDIMScheduler(T, clip_sample=clip, prediction_type=prediction_type), _hf_ddim(prediction_type, clip)
    ours.set_timesteps(steps)
    ref.set_timesteps(steps)
    assert ours.timesteps.tolist() == ref.timesteps.tolist()
    g = torch.Generator().manual_seed(steps)
    a = b = torch.randn(4, 16, 23, generator=g)
    for t in ref.timesteps:
        # a network output that is neither consistent nor small, so clipping and both branches matter
        pred = 1.5 * torch.randn(4, 16, 23, generator=g)
        a = ours.step(pred, int(t), a)
        b = ref.step(pred, t, b, eta=0.0).prev_sample
        torch.testing.assert_close(a, b, rtol=1e-5, atol=2e-5)
    assert ours.target(a, pred).data_ptr() == (pred if prediction_type == "epsilon" else a).data_ptr()
