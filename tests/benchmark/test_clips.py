"""Rollout clips: front view with the five pads' normal taxel forces beside it, a decodable mp4."""


import av
import numpy as np
import pandas as pd

from benchmark.clips import TAXEL_FULL_SCALE_N, compose, heat, write_clip
from reports import clips as C


def _episode(T=30, h=48, w=64):
    front = np.zeros((T, h, w, 3), np.uint8)
    front[:, :, : w // 2] = 200
    tactile = np.zeros((T, 5, 120, 3), np.float32)
    tactile[:, 1, 0, 0] = TAXEL_FULL_SCALE_N       # index pad, first taxel, at full scale
    return front, tactile


def test_heat_is_black_at_zero_and_saturates_at_full_scale():
    assert heat(np.array(0.0)).tolist() == [0, 0, 0]
    assert heat(np.array(TAXEL_FULL_SCALE_N)).tolist() == [255, 255, 255]
    assert heat(np.array(10.0)).tolist() == [255, 255, 255]
    mid = heat(np.array(TAXEL_FULL_SCALE_N / 3))
    assert mid[0] == 255 and mid[1] == 0                   # red before yellow


def test_compose_puts_the_view_and_the_pads_side_by_side():
    front, tactile = _episode()
    fr = compose(front, tactile, scale=3)
    assert fr.shape[0] == 30 and fr.shape[1] % 2 == 0 and fr.shape[2] % 2 == 0
    assert fr.shape[1] >= 144 and fr.shape[2] > 192
    np.testing.assert_array_equal(fr[0, :144, :192], np.repeat(np.repeat(front[0], 3, 0), 3, 1))
    side = fr[0, :, 192:]
    lit = np.argwhere((side == 255).all(-1))
    assert len(lit), "the loaded index taxel is drawn at full scale"
    ph = (lit[:, 0].min())
    assert ph > 0, "the index pad is the second from the top, below the thumb's"


def test_write_clip_is_a_decodable_mp4_and_long_episodes_are_thinned(tmp_path):
    front, tactile = _episode(T=30)
    p = write_clip(tmp_path / "c.mp4", front, tactile)
    frames = [f.to_ndarray(format="rgb24") for f in av.open(str(p)).decode(video=0)]
    assert len(frames) == 30 and frames[0].shape == compose(front[:1], tactile[:1]).shape[1:]
    assert 1_000 < p.stat().st_size < 200_000
    long_front, long_tac = _episode(T=700)
    q = write_clip(tmp_path / "d.mp4", long_front, long_tac, max_frames=300)
    assert len(list(av.open(str(q)).decode(video=0))) == 234      # every 3rd frame of 700
    assert not list(tmp_path.glob(".*tmp"))


def test_the_report_embeds_clips_within_its_budget(tmp_path):
    res = tmp_path / "results"
    front, tactile = _episode(T=20)
    write_clip(res / "clips" / "a.mp4", front, tactile)
    clips = pd.DataFrame([{"study": "policy", "task": "cup_picking", "hand": "xhand", "collector": "kinesthetic",
                           "variant": "full", "seed": 3, "success": False, "failure_reason": "cup_crushed",
                           "file": "clips/a.mp4"}])
    clips.to_csv(res / "clips.csv", index=False)
    table = C.read_clips(res / "clips.csv")
    html, n = C.to_html(table, res)
    assert n == 1 and "data:video/mp4;base64," in html and "failure: cup_crushed" in html
    html, n = C.to_html(table, res, budget_bytes=10)
    assert n == 0 and "not embedded" in html and "base64" not in html
    assert "clips/a.mp4" in C.to_markdown(table)
    assert C.to_html(C.read_clips(res / "absent.csv"), res)[1] == 0
