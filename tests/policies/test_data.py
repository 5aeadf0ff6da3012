import numpy as np
import pytest

from policies.data import SequenceDataset, dataset_fingerprint, load_replay_buffer, select_variant_images


def _ramp_buffer(lengths=(5, 3)):
    t = int(sum(lengths))
    frame = np.arange(t, dtype=np.float32)
    arrays = {"ee_pose": np.repeat(frame[:, None], 6, 1), "action": np.repeat(frame[:, None], 4, 1)}
    return arrays, np.cumsum(lengths)


def test_windows_pad_by_repeating_border_frames():
    arrays, ends = _ramp_buffer()
    ds = SequenceDataset(arrays, ends, obs_keys=["ee_pose"], obs_horizon=2, action_horizon=4)
    assert len(ds) == 8 and ds.action_dim == 4
    first = ds[0]
    assert first["ee_pose"].shape == (2, 6) and first["action"].shape == (4, 4)
    assert first["ee_pose"][:, 0].tolist() == [0, 0]  # before the episode start: repeat frame 0
    assert first["action"][:, 0].tolist() == [0, 1, 2, 3]
    assert ds[3]["action"][:, 0].tolist() == [3, 4, 4, 4]  # after the end: repeat the last frame
    second_ep = ds[5]  # first step of episode 2 (frames 5..7)
    assert second_ep["ee_pose"][:, 0].tolist() == [5, 5]  # never reaches into episode 1
    assert second_ep["action"][:, 0].tolist() == [5, 6, 7, 7]
    assert ds[7]["ee_pose"][:, 0].tolist() == [6, 7]
    with pytest.raises(IndexError):
        ds[8]


def test_bad_buffers_are_rejected():
    arrays, ends = _ramp_buffer()
    with pytest.raises(ValueError):
        SequenceDataset(arrays, [5, 9], obs_keys=["ee_pose"])
    with pytest.raises(KeyError):
        SequenceDataset(arrays, ends, obs_keys=["tactile"])


def test_fingerprint_sees_content_shape_and_segmentation():
    arrays, ends = _ramp_buffer()
    fp = dataset_fingerprint(arrays, ends)
    assert fp == dataset_fingerprint({k: v.copy() for k, v in arrays.items()}, ends.copy())
    assert len(fp) == 64
    changed = {k: v.copy() for k, v in arrays.items()}
    changed["action"][0, 0] += 1
    assert dataset_fingerprint(changed, ends) != fp
    assert dataset_fingerprint(arrays, [4, 8]) != fp
    assert dataset_fingerprint({**arrays, "ee_pose": arrays["ee_pose"][:, :5]}, ends) != fp


def test_variant_image_selection():
    raw, inp = np.zeros((2, 4, 4, 3), np.uint8), np.ones((2, 4, 4, 3), np.uint8)
    arrays = {"front_rgb": raw, "front_rgb_inpainted": inp, "wrist_rgb": raw}
    with_inp = select_variant_images(arrays, inpainting=True)
    assert with_inp["front_rgb"] is inp and with_inp["wrist_rgb"] is raw and "front_rgb_inpainted" not in with_inp
    assert select_variant_images(arrays, inpainting=False)["front_rgb"] is raw


def test_zarr_replay_buffer(tmp_path, make_buffer):
    zarr = pytest.importorskip("zarr")
    arrays, ends = make_buffer()
    root = zarr.open_group(str(tmp_path / "buf.zarr"), mode="w")
    data, meta = root.require_group("data"), root.require_group("meta")
    for k in ("ee_pose", "action"):
        data.create_array(k, data=arrays[k])
    meta.create_array("episode_ends", data=np.asarray(ends, np.int64))
    back, back_ends = load_replay_buffer(tmp_path / "buf.zarr")
    assert sorted(back) == ["action", "ee_pose"] and back_ends.tolist() == list(ends)
    assert np.array_equal(back["action"], arrays["action"])
    lazy, _ = load_replay_buffer(tmp_path / "buf.zarr", in_memory=False)
    ds = SequenceDataset(lazy, back_ends, obs_keys=["ee_pose"])
    assert np.array_equal(ds[3]["ee_pose"], arrays["ee_pose"][2:4])
