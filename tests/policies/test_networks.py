import math

import pytest
import torch

from policies.diffusion.encoders import BasicBlock, ResNetImageEncoder, SpatialSoftmax, TactileEncoder
from policies.diffusion.schedulers import DDIMScheduler, squaredcos_cap_v2_betas
from policies.diffusion.unet import ConditionalUnet1D


@pytest.mark.parametrize("down_dims", [(32,), (16, 32, 64)])
def test_unet_shape_and_conditioning(down_dims):
    torch.manual_seed(0)
    net = ConditionalUnet1D(23, global_cond_dim=10, diffusion_step_embed_dim=16, down_dims=down_dims, kernel_size=3)
    x = torch.randn(3, 16, 23)
    t = torch.tensor([0, 50, 99])
    cond = torch.randn(3, 10)
    out = net(x, t, cond)
    assert out.shape == (3, 16, 23)
    # the global condition and the step both change the output (FiLM is wired in)
    assert not torch.allclose(out, net(x, t, cond + 1.0))
    assert not torch.allclose(out, net(x, t.flip(0), cond))


def test_unet_rejects_indivisible_horizon():
    net = ConditionalUnet1D(4, 2, 8, (8, 16, 32), 3)
    with pytest.raises(ValueError):
        net(torch.randn(1, 6, 4), torch.tensor([1]), torch.randn(1, 2))


def test_resnet18_layout_and_feature_shape():
    enc = ResNetImageEncoder((64, 128, 256, 512), (2, 2, 2, 2), num_keypoints=32, feature_dim=64)
    assert sum(isinstance(m, BasicBlock) for m in enc.modules()) == 8
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in enc.modules())
    small = ResNetImageEncoder((8, 8, 16, 16), (1, 1, 1, 1), num_keypoints=4, feature_dim=8)
    assert small(torch.rand(5, 3, 24, 32)).shape == (5, 8)


def test_image_feature_is_not_mostly_zero():
    """The keypoints are projected by a plain Linear (robomimic's VisualCore): a ReLU head left
    66-79 % of the feature exactly 0 and the policy's conditioning without most of the image."""
    torch.manual_seed(0)
    enc = ResNetImageEncoder((8, 16, 16), (1, 1, 1), num_keypoints=8, feature_dim=16)
    assert not any(isinstance(m, torch.nn.ReLU) for m in enc.out.modules())
    feat = enc(torch.rand(32, 3, 32, 48))
    assert float((feat == 0).float().mean()) < 0.05
    assert float((feat < 0).float().mean()) > 0.2  # signed, not clipped at 0
    # different images give different features in every dimension
    assert (feat.std(0) > 0).all()


def test_spatial_softmax_finds_the_peak():
    head = SpatialSoftmax(1, 1)
    with torch.no_grad():
        head.keypoints.weight.fill_(1.0)
        head.keypoints.bias.zero_()
    x = torch.zeros(1, 1, 5, 9)
    x[0, 0, 4, 8] = 50.0  # bottom-right corner
    xy = head(x)
    assert xy.shape == (1, 2)
    assert torch.allclose(xy, torch.tensor([[1.0, 1.0]]), atol=1e-3)


def test_tactile_encoder_shares_weights_across_fingers():
    torch.manual_seed(0)
    enc = TactileEncoder(channels=(8, 8), finger_dim=4, hidden_dim=16, embed_dim=8)
    x = torch.rand(2, 5, 120, 3)
    perm = torch.tensor([3, 0, 4, 1, 2])
    per = enc.per_finger(x)
    assert per.shape == (2, 5, 4)
    assert torch.allclose(enc.per_finger(x[:, perm]), per[:, perm], atol=1e-6)
    assert enc(x).shape == (2, 8)
    # the MLP over the concatenation is order-aware: fingers are distinguishable
    assert not torch.allclose(enc(x[:, perm]), enc(x))
    with pytest.raises(ValueError):
        enc(torch.rand(2, 4, 120, 3))


def test_cosine_schedule_and_ddim_timesteps():
    betas = squaredcos_cap_v2_betas(100)
    assert betas.shape == (100,) and float(betas.max()) <= 0.999 and float(betas.min()) > 0
    s = DDIMScheduler(100)
    abar = s.alphas_cumprod
    assert torch.all(abar[1:] < abar[:-1]) and abar[-1] < 1e-3 and abar[0] > 0.999
    ts = s.set_timesteps(16)
    assert ts.tolist() == [90 - 6 * i for i in range(16)]


def test_add_noise_matches_closed_form():
    s = DDIMScheduler(100)
    x0, noise = torch.randn(4, 16, 3), torch.randn(4, 16, 3)
    t = torch.tensor([0, 10, 50, 99])
    xt = s.add_noise(x0, noise, t)
    for i, ti in enumerate(t.tolist()):
        a = float(s.alphas_cumprod[ti])
        assert torch.allclose(xt[i], math.sqrt(a) * x0[i] + math.sqrt(1 - a) * noise[i], atol=1e-6)


def test_ddim_with_oracle_noise_recovers_the_clean_sample():
    s = DDIMScheduler(100, clip_sample=True)
    s.set_timesteps(16)
    x0 = torch.rand(2, 16, 5) * 1.6 - 0.8
    x = torch.randn(2, 16, 5)
    for t in s.timesteps:
        a = float(s.alphas_cumprod[int(t)])
        eps = (x - math.sqrt(a) * x0) / math.sqrt(1 - a)  # the ideal denoiser
        x = s.step(eps, int(t), x)
    assert torch.allclose(x, x0, atol=1e-4)


def test_ddim_with_oracle_sample_recovers_the_clean_sample():
    s = DDIMScheduler(100, clip_sample=True, prediction_type="sample")
    s.set_timesteps(16)
    x0 = torch.rand(2, 16, 5) * 1.6 - 0.8
    x = torch.randn(2, 16, 5)
    for t in s.timesteps:
        x = s.step(x0, int(t), x)  # the ideal x0-predictor
    assert torch.allclose(x, x0, atol=1e-4)
    assert torch.equal(s.target(x0, x), x0)
    eps_s = DDIMScheduler(100)
    assert torch.equal(eps_s.target(x0, x), x)
    with pytest.raises(ValueError, match="epsilon"):
        DDIMScheduler(100, prediction_type="v_prediction")
