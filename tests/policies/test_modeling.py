import numpy as np
import pytest
import torch

from policies import EMA, DiffusionPolicy, Normalizer, make_config


def _policy(arrays, **over):
    cfg = make_config("tiny", **over).with_data_dims(arrays["action"].shape[-1], 6 + arrays["hand_qpos"].shape[-1])
    keys = (*cfg.obs_keys, "action")
    torch.manual_seed(0)
    return DiffusionPolicy(cfg, Normalizer.from_arrays({k: arrays[k] for k in keys}))


def test_action_dim_is_read_from_data_and_history_forms_agree(make_buffer, make_history):
    arrays, _ = make_buffer(n_joints=16)  # another hand: A = 6 + 16 + 5
    policy = _policy(arrays)
    hist = make_history(arrays, t=4)
    chunk = policy.predict_chunk(hist, seed=0)
    assert chunk.shape == (16, 27) and np.isfinite(chunk).all()
    stacked = {k: np.stack([h[k] for h in hist]) for k in hist[0]}
    assert np.allclose(policy.predict_chunk(stacked, seed=0), chunk)
    # a one-frame history is padded by repeating its first frame
    assert np.allclose(policy.predict_chunk(hist[-1:], seed=0), policy.predict_chunk([hist[-1]] * 2, seed=0))
    policy.reset(seed=5)
    a = policy.predict(hist)
    policy.reset(seed=5)
    assert np.allclose(policy.predict(hist), a)


def test_conditioning_uses_every_input(make_buffer, make_history):
    arrays, _ = make_buffer()
    policy = _policy(arrays)
    hist = make_history(arrays, t=4)
    cond = policy.encode_obs(policy.stack_history(hist))
    assert cond.shape == (1, policy.global_cond_dim) == (1, 2 * (2 * 8 + 8 + 18))
    for key in ("front_rgb", "wrist_rgb", "tactile", "hand_qpos"):
        changed = [dict(h) for h in hist]
        changed[-1][key] = (changed[-1][key] * 0 + 1).astype(changed[-1][key].dtype)
        assert not torch.allclose(policy.encode_obs(policy.stack_history(changed)), cond), key
    no_tac = _policy(arrays, use_tactile=False)
    assert no_tac.tactile_encoder is None and no_tac.global_cond_dim == 2 * (2 * 8 + 18)
    frames = make_history(arrays, t=4)  # frames of another size are resized to config.image_shape
    big = [{**h, "front_rgb": np.repeat(np.repeat(h["front_rgb"], 2, 0), 2, 1)} for h in frames]
    assert policy.predict_chunk(big, seed=0).shape == (16, 23)


def test_ema_power_schedule_and_averaging():
    net = torch.nn.Linear(2, 1)
    ema = EMA(net, power=0.75, max_decay=0.9999)
    assert ema.get_decay(0) == 0.0 and ema.get_decay(1) == 0.0
    assert abs(ema.get_decay(1001) - (1 - 1001**-0.75)) < 1e-12 and ema.get_decay(10**9) == 0.9999
    with torch.no_grad():
        net.weight.fill_(1.0)
    ema.step(net)  # decay 0: copy
    assert torch.allclose(ema.model.weight, torch.ones(1, 2))
    ema.optimization_step = 1001
    with torch.no_grad():
        net.weight.fill_(3.0)
    ema.step(net)
    d = 1 - 1000**-0.75
    assert torch.allclose(ema.model.weight, torch.full((1, 2), d * 1.0 + (1 - d) * 3.0))
    assert not ema.model.weight.requires_grad


def test_crop_augmentation_is_random_in_training_and_central_at_inference(buffer):
    arrays, _ = buffer
    cfg = make_config("tiny", crop_ratio=0.75).with_data_dims(23, 18)
    assert cfg.crop_shape == (24, 36) and cfg.feature_map_shape == (2, 3)
    policy = DiffusionPolicy(cfg, Normalizer.from_arrays(arrays))
    img = torch.arange(2 * 3 * 32 * 48, dtype=torch.float32).reshape(2, 3, 32, 48)
    policy.eval()
    centre = policy.crop(img)
    assert centre.shape == (2, 3, 24, 36) and torch.equal(centre, img[..., 4:28, 6:42])
    policy.train()
    torch.manual_seed(0)
    crops = [policy.crop(img) for _ in range(8)]
    assert all(c.shape == (2, 3, 24, 36) for c in crops)
    assert any(not torch.equal(c, centre) for c in crops)          # shifted crops occur
    # each image draws its own crop: image 1 is image 0 plus a constant, so equal offsets differ by it
    assert any(not torch.all(c[1] - c[0] == 3 * 32 * 48) for c in crops)
    with pytest.raises(ValueError, match="crop_ratio"):
        make_config("tiny", crop_ratio=0.2)
