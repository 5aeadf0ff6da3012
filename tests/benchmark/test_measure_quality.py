"""The one inpainting-quality workflow: segment + inpaint as preprocessing does, then compare with the
clean render; a perfect inpainter scores an infinite masked PSNR, doing nothing does not."""

import math

import numpy as np

from benchmark.preprocess import make_inpainter, make_segmenter
from benchmark.preprocess.base import ArrayContext
from benchmark.preprocess.measure import ROW_METRICS, measure_episode, quality_rows


def _scene(T=4, h=24, w=32):
    rng = np.random.default_rng(0)
    clean = {v: rng.integers(0, 255, (T, h, w, 3), dtype=np.uint8) for v in ("front", "wrist")}
    masks = {v: np.zeros((T, h, w), bool) for v in clean}
    frames = {}
    for v in clean:
        masks[v][:, 8:16, 10:20] = True
        frames[v] = clean[v].copy()
        frames[v][masks[v]] = (200, 150, 120)                # the operator's arm over the scene
    return frames, clean, masks


def test_measure_episode_scores_the_inpainting_against_the_clean_render():
    frames, clean, masks = _scene()
    ctx = ArrayContext(operator_masks=masks, clean_frames=clean)
    seg = make_segmenter("oracle", dilation_px=0, boundary_noise_px=0.0)
    filled, got_masks, result = measure_episode(frames, seg, make_inpainter("replay"), ctx)
    for v in frames:
        np.testing.assert_array_equal(got_masks[v], masks[v])
        np.testing.assert_array_equal(filled[v], clean[v])     # the replay inpainter restores the clean frame
        assert math.isinf(result["psnr_masked"][v]) and result["mask_iou"][v] == 1.0
    _, _, telea = measure_episode(frames, seg, make_inpainter("telea"), ctx)
    assert all(np.isfinite(telea["psnr_masked"][v]) for v in frames)


def test_quality_rows_are_one_per_view_in_the_csv_column_order():
    frames, clean, masks = _scene()
    ctx = ArrayContext(operator_masks=masks, clean_frames=clean)
    seg = make_segmenter("oracle", dilation_px=0, boundary_noise_px=0.0)
    results = [measure_episode(frames, seg, make_inpainter("telea"), ctx)[2] for _ in range(2)]
    rows = quality_rows(results, task="t", segmenter="oracle", inpainter="telea")
    assert [r["view"] for r in rows] == ["front", "wrist"]
    assert list(rows[0]) == ["task", "segmenter", "inpainter", "view", *ROW_METRICS, "frames"]
    assert rows[0]["frames"] == 8 and rows[0]["psnr_masked"] == results[0]["psnr_masked"]["front"]
