"""Observation modes (``rgb`` / ``state``), proprioceptive noise and the execution option."""

import numpy as np
import pytest
import torch

from policies import DiffusionPolicy, Normalizer, make_config
from policies.diffusion.configuration import OBS_MODES
from policies.variants import VARIANTS


def _state_buffer(make_buffer):
    arrays, ends = make_buffer()
    arrays["object_state"] = np.random.default_rng(1).normal(size=(len(arrays["action"]), 23)).astype(np.float32)
    return arrays, ends


def _policy(arrays, **over):
    cfg = make_config("tiny", **over)
    pdim = sum(int(np.prod(arrays[k].shape[1:])) for k in cfg.proprio_keys)
    cfg = cfg.with_data_dims(arrays["action"].shape[-1], pdim)
    torch.manual_seed(0)
    return DiffusionPolicy(cfg, Normalizer.from_arrays({k: arrays[k] for k in (*cfg.obs_keys, "action")}))


def test_state_mode_reads_the_scene_and_no_camera(make_buffer):
    arrays, _ = _state_buffer(make_buffer)
    policy = _policy(arrays, obs_mode="state")
    cfg = policy.config
    assert cfg.cameras == () and "object_state" in cfg.obs_keys and not any(k.endswith("_rgb") for k in cfg.obs_keys)
    assert not policy.image_encoders
    hist = [{k: arrays[k][i] for k in cfg.obs_keys} for i in (2, 3)]
    cond = policy.encode_obs(policy.stack_history(hist))
    changed = [dict(h) for h in hist]
    changed[-1]["object_state"] = changed[-1]["object_state"] + 1.0
    assert not torch.allclose(policy.encode_obs(policy.stack_history(changed)), cond)
    assert policy.predict_chunk(hist, seed=0).shape == (16, arrays["action"].shape[-1])
    # 32x48 frames are too small for the tiny encoder's feature map; without cameras that is no error
    make_config("tiny", obs_mode="state", image_shape=(8, 8))
    with pytest.raises(ValueError, match="feature map"):
        make_config("tiny", obs_mode="rgb", image_shape=(8, 8))


def test_unknown_modes_list_the_valid_ones():
    with pytest.raises(KeyError, match="rgb, state"):
        make_config("tiny", obs_mode="depth")
    with pytest.raises(ValueError, match="receding"):
        make_config("tiny", execution="sometimes")
    assert set(OBS_MODES) == {"rgb", "state"}


def test_every_variant_says_where_it_applies():
    for name in VARIANTS.names():
        v = VARIANTS.get(name)
        assert v.applies_to("rgb") and all(m in OBS_MODES for m in v.obs_modes), name
    # there are no frames to inpaint in the state mode
    assert not VARIANTS.get("no_inpainting").applies_to("state")
    assert VARIANTS.get("no_tactile").applies_to("state")


def test_proprio_noise_perturbs_only_the_robot_state_and_only_in_training(make_buffer):
    arrays, _ = _state_buffer(make_buffer)
    quiet, noisy = _policy(arrays, obs_mode="state"), _policy(arrays, obs_mode="state", proprio_noise=0.5)
    noisy.load_state_dict(quiet.state_dict())
    batch = {k: torch.from_numpy(np.stack([arrays[k][i:i + 2] for i in range(4)])) for k in quiet.config.obs_keys}
    g = lambda: torch.Generator().manual_seed(0)  # noqa: E731
    for p in (quiet, noisy):
        p.train()
    c_quiet, c_noisy = quiet.encode_obs(batch, g()), noisy.encode_obs(batch, g())
    d = (c_noisy - c_quiet).reshape(4, 2, -1)
    n_state = 23   # the scene's own dims (first in the per-frame layout of the state mode) are untouched
    tac = noisy.config.tactile_embed_dim
    assert torch.all(d[..., : tac + n_state] == 0)
    assert 0.3 < float(d[..., tac + n_state:].detach().std()) < 0.7   # the robot's state: noise of std 0.5
    noisy.eval()
    assert torch.equal(noisy.encode_obs(batch, g()), quiet.eval().encode_obs(batch, g()))


def test_relative_actions_are_chunks_minus_the_current_pose_and_come_back_absolute(make_buffer, tmp_path):
    from policies.trainer import Trainer, relative_chunks

    arrays, ends = make_buffer(episode_lengths=(20, 15))
    trainer = Trainer(make_config("tiny", relative_actions=True), arrays, ends, tmp_path, max_steps=1, progress=False)
    rel = relative_chunks(trainer.dataset).reshape(len(trainer.dataset), 16, -1)
    # sample 5 (episode 0): rows 5..20 clipped to the episode end 19, minus ee_pose[5] on the pose dims
    rows = np.clip(np.arange(5, 21), 0, 19)
    np.testing.assert_allclose(rel[5, :, :6], arrays["action"][rows, :6] - arrays["ee_pose"][5, :6], atol=1e-6)
    np.testing.assert_allclose(rel[5, :, 6:], arrays["action"][rows, 6:], atol=1e-6)
    policy = trainer.policy
    obs = {"ee_pose": torch.from_numpy(arrays["ee_pose"][None, 4:6])}
    a = torch.from_numpy(arrays["action"][None, 5:21])
    back = policy.to_relative(policy.to_relative(a, obs), obs, sign=1.0)
    torch.testing.assert_close(back, a)
    # the normaliser is fitted on what the network predicts: the relative chunks
    lo = rel.reshape(-1, rel.shape[-1])[:, 0].min()
    y = policy.normalizer.normalize("action", torch.full((1, 23), float(lo)))
    assert float(y[0, 0]) == pytest.approx(-1, abs=1e-4)
    with pytest.raises(ValueError, match="ee_pose"):
        make_config("tiny", relative_actions=True, proprio_keys=("hand_qpos",))


def test_object_relative_conditions_on_each_object_minus_the_tcp(make_buffer, tmp_path):
    from policies.data import object_relative
    from policies.trainer import Trainer

    arrays, ends = _state_buffer(make_buffer)
    dims = (0, 9)     # two objects whose positions start at 0 and 9 of object_state
    rel = object_relative(arrays["object_state"], arrays["ee_pose"], dims)
    np.testing.assert_allclose(rel[7, 3:], arrays["object_state"][7, 9:12] - arrays["ee_pose"][7, :3], atol=1e-6)
    t = object_relative(torch.from_numpy(arrays["object_state"]), torch.from_numpy(arrays["ee_pose"]), dims)
    np.testing.assert_allclose(t.numpy(), rel, atol=1e-6)
    trainer = Trainer(make_config("tiny", obs_mode="state", object_relative=True, object_pos_dims=dims), arrays, ends,
                      tmp_path, max_steps=1, progress=False)
    policy, base = trainer.policy, _policy(arrays, obs_mode="state")
    assert policy.config.proprio_dim == base.config.proprio_dim + 6
    hist = [{k: arrays[k][i] for k in policy.config.obs_keys} for i in (2, 3)]
    cond = policy.encode_obs(policy.stack_history(hist))
    assert cond.shape[-1] == base.encode_obs(base.stack_history(hist)).shape[-1] + 2 * 6
    # normalised over the demos' range of each offset, like any proprioceptive key
    lo, hi = rel[:, 0].min(), rel[:, 0].max()
    y = policy.normalizer.normalize("object_rel", torch.tensor([[lo] * 6, [hi] * 6]))
    np.testing.assert_allclose(y[:, 0].numpy(), [-1, 1], atol=1e-4)
    with pytest.raises(ValueError, match="object_state and ee_pose"):
        make_config("tiny", obs_mode="rgb", object_relative=True)
