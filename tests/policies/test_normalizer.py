import numpy as np
import torch

from policies.normalizer import Normalizer


def test_round_trip_and_ranges(make_buffer):
    arrays, _ = make_buffer(constant_dims=True)
    norm = Normalizer.from_arrays(arrays)
    for key in ("action", "ee_pose", "hand_qpos", "fingertip_force", "tactile"):
        x = torch.from_numpy(arrays[key])
        y = norm.normalize(key, x)
        assert torch.isfinite(y).all()
        assert torch.allclose(norm.unnormalize(key, y), x, atol=1e-4)
    act = norm.normalize("action", torch.from_numpy(arrays["action"]))
    varying = torch.ones(23, dtype=torch.bool)
    varying[2] = False  # ee_pose[:, 2] (hence action[:, 2]) is constant in this buffer
    assert torch.allclose(act.min(0).values[varying], torch.tensor(-1.0), atol=1e-5)
    assert torch.allclose(act.max(0).values[varying], torch.tensor(1.0), atol=1e-5)
    assert torch.allclose(act[:, 2], torch.tensor(0.0))
    img = norm.normalize("front_rgb", torch.from_numpy(arrays["front_rgb"]))
    assert img.dtype == torch.float32 and img.min() >= 0 and img.max() <= 1 and img.max() > 0.9


def test_constant_dims_do_not_produce_nan():
    x = np.zeros((10, 3), np.float32)
    x[:, 0] = np.linspace(-2, 2, 10)
    x[:, 1] = 0.5  # constant
    norm = Normalizer.from_arrays({"ee_pose": x, "tactile": np.zeros((10, 5, 120, 3), np.float32)})
    y = norm.normalize("ee_pose", torch.from_numpy(x))
    assert torch.isfinite(y).all()
    assert torch.allclose(y[:, 1], torch.zeros(10)) and torch.allclose(y[:, 2], torch.zeros(10))
    assert torch.allclose(norm.unnormalize("ee_pose", y), torch.from_numpy(x))
    tac = norm.normalize("tactile", torch.zeros(2, 5, 120, 3))  # never touched: scale falls back to 1
    assert torch.isfinite(tac).all() and (tac == 0).all()


def test_tactile_keeps_zero_contact_at_zero(make_buffer):
    arrays, _ = make_buffer()
    norm = Normalizer.from_arrays(arrays, keys=["tactile"])
    y = norm.normalize("tactile", torch.from_numpy(arrays["tactile"]))
    assert abs(float(y.abs().max()) - 1.0) < 1e-6
    assert float(norm.normalize("tactile", torch.zeros(1)).item()) == 0.0


def test_state_dict_round_trip(make_buffer, tmp_path):
    arrays, _ = make_buffer()
    norm = Normalizer.from_arrays(arrays)
    torch.save(norm.state_dict(), tmp_path / "n.pt")
    back = Normalizer.from_state_dict(torch.load(tmp_path / "n.pt", weights_only=True))
    x = torch.from_numpy(arrays["hand_qpos"])
    assert torch.equal(back.normalize("hand_qpos", x), norm.normalize("hand_qpos", x))
    assert back.modes == norm.modes
