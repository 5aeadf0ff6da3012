"""Operator segmentation + inpainting (benchmark.preprocess) on synthetic occluded episodes."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from benchmark.preprocess import (
    INPAINTERS,
    SEGMENTERS,
    ArrayContext,
    MissingSimStateError,
    PreprocessContext,
    aggregate_episodes,
    evaluate_episode,
    make_inpainter,
    make_segmenter,
    mask_iou,
    preprocess_episode,
    psnr,
    ssim,
)
from benchmark.registry import UnknownNameError

T, H, W = 24, 96, 128
SKIN = np.array([0.87, 0.68, 0.55])
PAN = (2, 1)  # wrist view: background shift per frame (x, y) in pixels


def _background(h: int, w: int, rng: np.random.Generator) -> np.ndarray:
    """Grey-brown wood-grain table with a few coloured objects and white/grey/dark robot parts."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    grain = 0.5 + 0.5 * np.sin(xx * 0.35 + 3.0 * np.sin(yy * 0.05) + 0.02 * yy)
    noise = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), 1.5)
    shade = 0.8 + 0.12 * grain + 0.08 * noise
    img = shade[..., None] * np.array([0.50, 0.45, 0.40], np.float32)
    colours = [(0.85, 0.15, 0.12), (0.15, 0.6, 0.2), (0.15, 0.25, 0.8), (0.9, 0.8, 0.15),
               (0.95, 0.95, 0.95), (0.6, 0.6, 0.62), (0.12, 0.12, 0.14), (0.9, 0.45, 0.1)]
    for i in range(14):
        c = np.array(colours[i % len(colours)], np.float32)
        x, y = int(rng.integers(0, w - 14)), int(rng.integers(0, h - 14))
        dx, dy = int(rng.integers(6, 16)), int(rng.integers(6, 16))
        lit = np.linspace(1.0, 0.7, dy, dtype=np.float32)[:, None, None]
        img[y:y + dy, x:x + dx] = c * lit
    return np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8)


def _operator(t: int, h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """A shaded skin-coloured forearm (capsule from the bottom edge) plus hand blob, moving over time.

    Shading mimics MuJoCo's lights: ambient 0.1 + headlight diffuse 0.4 * n.v + directional 0.7 * n.l
    (clipped at 1) + a white specular lobe. Returns (rgb uint8 (h,w,3), mask (h,w) bool).
    """
    phase = t / (T - 1)
    hand = np.array([w * (0.25 + 0.5 * phase), h * (0.35 + 0.1 * np.sin(2 * np.pi * phase))])
    elbow = np.array([w * 0.55, h * 1.15])
    radius = 0.1 * h
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    p = np.stack([xx, yy], -1)
    ab = hand - elbow
    u = np.clip(((p - elbow) @ ab) / (ab @ ab), 0.0, 1.0)
    closest = elbow + u[..., None] * ab
    d = np.linalg.norm(p - closest, axis=-1)
    hand_d = np.linalg.norm((p - hand) / np.array([1.6, 1.3]), axis=-1)
    # normal of a tube / ellipsoid seen from above: in-plane offset + out-of-plane component
    r_tube = np.clip(d / radius, 0, 1)
    r_hand = np.clip(hand_d / radius, 0, 1)
    r = np.minimum(r_tube, r_hand)
    mask = r < 1.0
    off = np.where((r_tube <= r_hand)[..., None], p - closest, (p - hand) / np.array([1.6, 1.3]))
    off = off / (np.linalg.norm(off, axis=-1, keepdims=True) + 1e-9)
    n = np.concatenate([off * r[..., None], np.sqrt(1 - r**2)[..., None]], -1)
    light = np.array([0.3, -0.4, 0.87])
    light /= np.linalg.norm(light)
    diffuse = 0.1 + 0.4 * n[..., 2] + 0.7 * np.clip(n @ light, 0, None)
    half = light + np.array([0, 0, 1.0])
    half /= np.linalg.norm(half)
    spec = 0.25 * np.clip(n @ half, 0, None) ** 16
    rgb = np.clip(diffuse[..., None] * SKIN + spec[..., None], 0, 1)
    return (rgb * 255 + 0.5).astype(np.uint8), mask


def _episode(camera: str, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frames, masks, clean): the operator composited over a static or panning background."""
    rng = np.random.default_rng(seed)
    pad = (PAN[0] * T + 1, PAN[1] * T + 1) if camera == "wrist" else (0, 0)
    bg = _background(H + pad[1], W + pad[0], rng)
    clean = np.empty((T, H, W, 3), np.uint8)
    masks = np.empty((T, H, W), bool)
    frames = np.empty_like(clean)
    for t in range(T):
        ox, oy = (PAN[0] * t, PAN[1] * t) if camera == "wrist" else (0, 0)
        clean[t] = bg[oy:oy + H, ox:ox + W]
        arm, m = _operator(t, H, W)
        masks[t] = m
        frames[t] = np.where(m[..., None], arm, clean[t])
    return frames, masks, clean


@pytest.fixture(scope="module")
def episode():
    data = {view: _episode(view, seed=i) for i, view in enumerate(("front", "wrist"))}
    frames = {v: d[0] for v, d in data.items()}
    masks = {v: d[1] for v, d in data.items()}
    clean = {v: d[2] for v, d in data.items()}
    return frames, masks, clean


@pytest.fixture(scope="module")
def ctx(episode):
    _, masks, clean = episode
    return ArrayContext(operator_masks=masks, clean_frames=clean, seed=3)


@pytest.fixture(scope="module")
def inpainted(episode, ctx):
    frames, masks, _ = episode
    return {
        name: {v: make_inpainter(name).inpaint(frames[v], masks[v], ctx, view=v) for v in frames}
        for name in INPAINTERS.names()
    }


def test_registries_hold_the_builtins():
    assert isinstance(ArrayContext(), PreprocessContext)
    assert {"none", "telea", "temporal", "replay"} <= set(INPAINTERS.names())
    assert {"oracle", "skin"} <= set(SEGMENTERS.names())


def test_operator_covers_a_sensible_fraction(episode):
    _, masks, _ = episode
    for m in masks.values():
        assert 0.05 < m.mean() < 0.3


@pytest.mark.parametrize("view", ["front", "wrist"])
def test_every_inpainter_keeps_unmasked_pixels_bit_identical(episode, inpainted, view):
    frames, masks, _ = episode
    outside = ~masks[view]
    for name, out in inpainted.items():
        assert out[view].dtype == np.uint8 and out[view].shape == frames[view].shape, name
        assert np.array_equal(out[view][outside], frames[view][outside]), name


def test_none_is_identity_and_replay_is_clean(episode, inpainted):
    frames, _, clean = episode
    for v in frames:
        assert np.array_equal(inpainted["none"][v], frames[v])
        assert np.array_equal(inpainted["replay"][v], clean[v])


def test_temporal_beats_telea_on_masked_psnr(episode, inpainted):
    _, masks, clean = episode
    for v in ("front", "wrist"):
        p_telea = psnr(inpainted["telea"][v], clean[v], masks[v])
        p_temp = psnr(inpainted["temporal"][v], clean[v], masks[v])
        p_none = psnr(inpainted["none"][v], clean[v], masks[v])
        print(f"{v}: masked PSNR none {p_none:.2f} telea {p_telea:.2f} temporal {p_temp:.2f} dB")
        assert p_temp > p_telea + 1.0 > p_none + 1.0, v


def _pan_with_image_fixed_occluder(seed: int = 5, pan: tuple[int, int] = (2, 1)):
    """Wrist-camera case: the background pans, the occluder (the operator's hand) stays put in the image,
    so no pixel under it is ever visible at the same image position: only flow can bring it back."""
    rng = np.random.default_rng(seed)
    bg = _background(H + pan[1] * T + 1, W + pan[0] * T + 1, rng)
    clean = np.stack([bg[pan[1] * t:pan[1] * t + H, pan[0] * t:pan[0] * t + W] for t in range(T)])
    m = np.zeros((H, W), np.uint8)
    cv2.ellipse(m, (44, 34), (22, 14), 20, 0, 360, 1, -1)
    masks = np.repeat(m.astype(bool)[None], T, axis=0)
    frames = np.where(masks[..., None], np.array([222, 173, 140], np.uint8), clean)
    return frames, masks, clean


def test_temporal_recovers_a_panning_background_behind_an_image_fixed_occluder():
    frames, masks, clean = _pan_with_image_fixed_occluder()
    inp = make_inpainter("temporal")
    out = inp.inpaint(frames, masks)
    assert inp.last_camera_motion_ == "moving"
    assert np.array_equal(out[~masks], frames[~masks])
    p_temp, p_telea = psnr(out, clean, masks), psnr(make_inpainter("telea").inpaint(frames, masks), clean, masks)
    print(f"pan, image-fixed occluder: masked PSNR telea {p_telea:.2f} temporal {p_temp:.2f} dB")
    assert p_temp > p_telea + 3.0
    # the zero-flow (static) rule cannot help here: the hole is never unmasked at the same position
    static = make_inpainter("temporal", camera_motion="static").inpaint(frames, masks)
    assert np.array_equal(static, make_inpainter("telea").inpaint(frames, masks))


def test_temporal_static_camera_recovers_static_background_exactly(episode):
    """Front view: where a pixel shows the same background before and after it is occluded, the
    temporal inpainter returns that background (no spatial smoothing mixed in)."""
    frames, masks, clean = episode
    f, m, c = frames["front"], masks["front"], clean["front"]
    seen_before = np.logical_or.accumulate(~m, axis=0)
    seen_after = np.logical_or.accumulate(~m[::-1], axis=0)[::-1]
    both = m & seen_before & seen_after
    assert both.mean() > 0.3 * m.mean()
    out = make_inpainter("temporal", agree_telea_weight=0.0).inpaint(f, m)
    assert np.array_equal(out[both], c[both])
    # by default agreeing pairs are shrunk towards Telea (weight 1 against 2): closer to the truth than it
    tel = make_inpainter("telea").inpaint(f, m)
    out = make_inpainter("temporal").inpaint(f, m)
    both3 = np.repeat(both[..., None], 3, -1)
    assert psnr(out, c, both) > psnr(tel, c, both) + 3.0
    assert np.allclose(out[both3], (2.0 * c[both3] + tel[both3]) / 3.0, atol=1.0)


def test_temporal_static_camera_blends_disagreeing_observations_with_telea():
    """One masked pixel, seen as black before and white after: the two observations disagree, so the
    estimate is their mean blended with the frame's Telea fill (weights 1, 1, telea_weight)."""
    t_n, h, w = 3, 9, 9
    frames = np.full((t_n, h, w, 3), 100, np.uint8)
    masks = np.zeros((t_n, h, w), bool)
    masks[1, 3:6, 3:6] = True
    frames[0, 3:6, 3:6] = 0
    frames[2, 3:6, 3:6] = 250
    frames[1, 3:6, 3:6] = (222, 173, 140)
    tel = make_inpainter("telea").inpaint(frames, masks)[1, 4, 4].astype(float)
    assert np.allclose(tel, 100, atol=2)  # Telea sees only the uniform surround
    for wt in (0.0, 1.0, 3.0):
        out = make_inpainter("temporal", camera_motion="static", telea_weight=wt).inpaint(frames, masks)
        expect = (0.0 + 250.0 + wt * tel) / (2.0 + wt)
        assert np.allclose(out[1, 4, 4], np.rint(expect), atol=1), wt
        assert np.array_equal(out[~masks], frames[~masks])
    # agreeing observations: their mean, shrunk towards Telea by agree_telea_weight (0: exactly their mean)
    frames[2, 3:6, 3:6] = 4
    for wa in (0.0, 1.0):
        out = make_inpainter("temporal", camera_motion="static", agree_telea_weight=wa).inpaint(frames, masks)
        assert np.allclose(out[1, 4, 4], np.rint((2.0 * 2.0 + wa * tel) / (2.0 + wa)), atol=1), wa


def test_temporal_uses_only_frames_and_masks(episode, ctx):
    """Not privileged: the context (clean renders, simulator segmentation) changes nothing."""
    frames, masks, _ = episode
    inp = make_inpainter("temporal")
    assert not inp.privileged
    for v in ("front", "wrist"):
        with_ctx = inp.inpaint(frames[v], masks[v], ctx, view=v)
        assert np.array_equal(with_ctx, inp.inpaint(frames[v], masks[v]))


def test_temporal_detects_camera_motion(episode):
    frames, masks, _ = episode
    inp = make_inpainter("temporal")
    inp.inpaint(frames["front"], masks["front"])
    assert inp.last_camera_motion_ == "static"
    inp.inpaint(frames["wrist"], masks["wrist"])
    assert inp.last_camera_motion_ == "moving"


def test_oracle_segmenter_exact_dilated_and_noisy(episode, ctx):
    frames, masks, _ = episode
    for v in frames:
        exact = make_segmenter("oracle").segment(frames[v], ctx, view=v)
        assert exact.dtype == np.bool_ and np.array_equal(exact, masks[v])
        dil = make_segmenter("oracle", dilation_px=3).segment(frames[v], ctx, view=v)
        assert np.all(dil[masks[v]]) and dil.sum() > masks[v].sum()
        seg = make_segmenter("oracle", boundary_noise_px=2.0)
        noisy = seg.segment(frames[v], ctx, view=v)
        assert not np.array_equal(noisy, masks[v])
        assert 0.7 < mask_iou(noisy, masks[v]) < 1.0
        assert np.array_equal(noisy, seg.segment(frames[v], ctx, view=v))  # seeded
        other = ArrayContext(operator_masks=ctx.operator_masks, seed=ctx.seed + 1)
        assert not np.array_equal(noisy, seg.segment(frames[v], other, view=v))


def test_oracle_without_segmentation_is_a_clear_error(episode):
    frames, _, _ = episode
    with pytest.raises(RuntimeError, match="segmentation"):
        make_segmenter("oracle").segment(frames["front"], ArrayContext(views=("front",)), view="front")


def test_skin_segmenter_iou(episode):
    frames, masks, _ = episode
    seg = make_segmenter("skin")
    for v in frames:
        iou = mask_iou(seg.segment(frames[v], view=v), masks[v])
        print(f"{v}: skin segmenter IoU {iou:.3f}")
        assert iou > 0.5, v
    # the colour test alone must reject the background: no false positives on clean frames
    _, _, clean = episode
    for v in clean:
        assert seg.segment(clean[v]).mean() < 0.01


def test_replay_without_clean_render_names_qpos_qvel(episode):
    frames, masks, _ = episode
    inp = make_inpainter("replay")
    for ctx in (None, ArrayContext(operator_masks=masks)):
        with pytest.raises(MissingSimStateError, match=r"qpos/qvel"):
            inp.inpaint(frames["front"], masks["front"], ctx, view="front")


def test_validation_errors_name_the_shapes(episode):
    frames, masks, _ = episode
    f, m = frames["front"], masks["front"]
    inp = make_inpainter("telea")
    with pytest.raises(ValueError, match=r"\(24, 96, 128\).*\(24, 96, 127\)"):
        inp.inpaint(f, m[:, :, :-1])
    with pytest.raises(ValueError, match="bool"):
        inp.inpaint(f, m.astype(np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        inp.inpaint(f.astype(np.float32), m)
    with pytest.raises(ValueError, match=r"\(T, H, W, 3\).*\(24, 96, 128, 4\)"):
        make_segmenter("skin").segment(np.zeros((T, H, W, 4), np.uint8))
    with pytest.raises(ValueError, match=r"\(24, 96, 128\)"):
        make_segmenter("oracle").segment(f, ArrayContext(operator_masks={"front": m[:-1]}))


def test_unknown_names_list_valid_ones():
    with pytest.raises(UnknownNameError) as e:
        make_inpainter("propainter-gpu")
    for name in ("none", "replay", "telea", "temporal"):
        assert name in str(e.value)
    with pytest.raises(ValueError, match="oracle.*skin"):
        make_segmenter("grounded-sam")


def test_psnr_ssim_sanity():
    rng = np.random.default_rng(0)
    a = rng.integers(0, 256, (4, 32, 40, 3), dtype=np.uint8)
    assert psnr(a, a) == math.inf and ssim(a, a) == pytest.approx(1.0, abs=1e-9)
    grey = np.full((4, 64, 64, 3), 128, np.uint8)
    noisy = np.clip(np.rint(128 + rng.normal(0, 10, grey.shape)), 0, 255).astype(np.uint8)
    assert psnr(noisy, grey) == pytest.approx(10 * math.log10(255**2 / 100), abs=0.5)
    assert 0 < ssim(noisy, grey) < 0.9
    m = np.zeros(grey.shape[:3], bool)
    m[:, 10:20, 10:20] = True
    half = grey.copy()
    half[m] = noisy[m]
    assert psnr(half, grey, ~m) == math.inf
    assert psnr(half, grey, m) == pytest.approx(psnr(noisy, grey, m))
    assert math.isnan(psnr(a, a, np.zeros(a.shape[:3], bool)))
    assert mask_iou(np.zeros((2, 3, 3), bool), np.zeros((2, 3, 3), bool)) == 1.0
    assert mask_iou(m, m) == 1.0 and mask_iou(m, ~m) == 0.0


def test_preprocess_and_evaluate_episode(episode, ctx):
    frames, masks, clean = episode
    out, seg_masks = preprocess_episode(frames, make_segmenter("oracle", dilation_px=1), "temporal", ctx)
    assert set(out) == set(seg_masks) == {"front", "wrist"}
    res = evaluate_episode(frames, clean, seg_masks, masks, out)
    for key in ("psnr_masked", "psnr_full", "ssim_masked", "ssim_full", "mask_iou"):
        assert set(res[key]) == {"front", "wrist"}, key
    for v in frames:
        assert res["psnr_full"][v] > res["psnr_masked"][v] > 15
        assert 0.5 < res["ssim_masked"][v] < res["ssim_full"][v] <= 1.0
        assert 0.5 < res["mask_iou"][v] < 1.0
    raw = evaluate_episode(frames, clean, masks, masks, frames)
    agg = aggregate_episodes([res, raw])
    assert agg["n_frames"] == {"front": 2 * T, "wrist": 2 * T}
    for v in frames:
        mean = (res["psnr_masked"][v] + raw["psnr_masked"][v]) / 2
        assert agg["psnr_masked"][v] == pytest.approx(mean)
        assert raw["mask_iou"][v] == 1.0


def test_skin_motion_cue_drops_static_skin_coloured_background(episode):
    frames, masks, _ = episode
    f = frames["front"].copy()
    patch = np.zeros(masks["front"].shape, bool)
    patch[:, 74:94, 2:24] = True  # a static skin-coloured object, never under the operator
    assert not (patch & masks["front"]).any()
    f[patch] = (SKIN * 0.9 * 255).astype(np.uint8)
    colour_only = make_segmenter("skin").segment(f)
    with_motion = make_segmenter("skin", motion=True).segment(f)
    assert colour_only[patch].mean() > 0.9
    assert with_motion[patch].mean() < 0.05
    iou = mask_iou(with_motion, masks["front"])
    print(f"front: skin+motion IoU {iou:.3f} (colour only {mask_iou(colour_only, masks['front']):.3f})")
    assert iou > 0.5


@pytest.mark.parametrize("name", ["telea", "temporal"])
def test_inpainter_edge_cases(episode, name):
    frames, masks, clean = episode
    f, m = frames["wrist"], masks["wrist"]
    inp = make_inpainter(name)
    assert np.array_equal(inp.inpaint(f, np.zeros_like(m)), f)  # nothing to remove
    one = inp.inpaint(f[:1], m[:1])  # single frame: no neighbours, telea fallback
    assert np.array_equal(one[0][~m[0]], f[0][~m[0]])
    full = m.copy()
    full[3] = True  # a frame entirely masked must still come back filled, no crash
    out = inp.inpaint(f, full)
    assert out.shape == f.shape and np.array_equal(out[~full], f[~full])


def test_perf_inpainters_smoke():
    from benchmark.preprocess.perf import TARGET_FPS, perf_inpainters, synthetic_occluded_episode

    _, m, _ = synthetic_occluded_episode()
    assert 0.12 < m.mean() < 0.18
    fps = perf_inpainters(n_frames=20, repeats=1)
    # the probe runs and reports every inpainter; speed targets are printed by `make perf`,
    # never asserted in a test (shared machines are noisy)
    assert set(fps) == set(INPAINTERS.names())
    assert all(v > 0 for v in fps.values()) and set(TARGET_FPS) <= set(fps)
