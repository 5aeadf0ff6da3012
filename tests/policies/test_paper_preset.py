import numpy as np
import pytest

from policies import PRESETS, DiffusionConfig, Trainer, make_config
from policies.diffusion.encoders import BasicBlock


def test_paper_preset_values():
    cfg = make_config("paper")
    assert (cfg.obs_horizon, cfg.action_horizon, cfg.num_inference_steps, cfg.num_train_timesteps) == (
        2,
        16,
        16,
        100,
    )
    assert cfg.down_dims == (256, 512, 1024) and cfg.image_encoder == "resnet18"
    assert cfg.image_shape == (240, 320) and cfg.cameras == ("front", "wrist")
    assert cfg.lr == 1e-4 and cfg.betas == (0.95, 0.999) and cfg.batch_size == 64
    assert cfg.prediction_type == "epsilon"  # DP's objective; quick predicts x0
    assert cfg.crop_shape == (216, 288)  # DP's real-robot image config: random 216x288 crops of 240x320
    assert make_config("quick").prediction_type == "sample"
    assert make_config("quick").down_dims == (64, 128) and make_config("quick").image_shape == (96, 128)
    assert set(PRESETS) >= {"tiny", "quick", "paper"}
    assert DiffusionConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(KeyError):
        make_config("huge")
    with pytest.raises(ValueError):
        make_config("tiny", image_encoder="vit")
    with pytest.raises(ValueError, match="sample"):
        make_config("tiny", prediction_type="v_prediction")
    assert cfg.feature_map_shape == (7, 9) and make_config("quick").feature_map_shape == (3, 4)
    with pytest.raises(ValueError, match="feature map"):
        make_config("quick", image_shape=(24, 32))  # 1x1 map: the keypoints would carry nothing


def test_paper_network_trains_one_step_on_cpu(make_buffer, make_history, tmp_path):
    arrays, ends = make_buffer(episode_lengths=(3,), hw=(240, 320))
    trainer = Trainer(make_config("paper", batch_size=2), arrays, ends, tmp_path, max_steps=1, progress=False)
    policy = trainer.policy
    for cam in ("front", "wrist"):
        blocks = [m for m in policy.image_encoders[cam].modules() if isinstance(m, BasicBlock)]
        assert len(blocks) == 8
    n_params = sum(p.numel() for p in policy.parameters())
    n_unet = sum(p.numel() for p in policy.unet.parameters())
    n_resnet = sum(p.numel() for p in policy.image_encoders["front"].parameters())
    assert 60e6 < n_unet < 75e6  # Diffusion Policy's U-Net at (256, 512, 1024) is ~65 M
    assert 11.0e6 < n_resnet < 11.5e6  # ResNet-18 trunk ~11.2 M + keypoint head
    assert n_params == n_unet + 2 * n_resnet + sum(p.numel() for p in policy.tactile_encoder.parameters())
    before = policy.unet.final_conv[1].weight.detach().clone()
    result = trainer.train()
    assert result.step == 1 and np.isfinite(result.losses[0])
    assert not np.allclose(before.numpy(), policy.unet.final_conv[1].weight.detach().numpy())
