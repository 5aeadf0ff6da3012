"""Occlusion removal on real kinesthetic episodes: the operator is really gone after `replay`,
and bad input fails clearly."""

import json
import subprocess
import sys

import numpy as np
import pytest

from benchmark.dataset import Episode, EpisodeStore
from benchmark.preprocess import make_inpainter, make_segmenter
from collectors import make_collection_env, make_collector
from collectors.operator.body import operator_geom_ids
from collectors.recording import render_option
from collectors.replay import SimReplayContext


@pytest.fixture(scope="module")
def kin_episode():
    collector = make_collector("kinesthetic")
    env = make_collection_env(collector, "free_object", "xhand", 48, 64)
    ep = collector.collect(env, "free_object", 0)
    env.close()
    return ep


def test_replay_removes_every_operator_pixel(kin_episode):
    ep = kin_episode
    ctx = SimReplayContext(ep)
    skin = make_segmenter("skin")
    replay = make_inpainter("replay")
    for view in ("front", "wrist"):
        raw = ep.data[f"{view}_rgb"]
        mask = ctx.operator_mask(view)
        assert mask.mean() > 0.01, f"the operator should occlude part of the {view} view"
        out = replay.inpaint(raw, mask, ctx, view=view)
        assert np.array_equal(out[~mask], raw[~mask]), "pixels outside the mask are untouched"
        assert not np.array_equal(out[mask], raw[mask])
        # the filled pixels are the clean render, and a skin detector finds the operator gone
        assert np.array_equal(out[mask], ctx.render_clean(view)[mask])
        before, after = skin.segment(raw).sum(), skin.segment(out).sum()
        assert after < 0.1 * before, (view, before, after)
    # and the clean render's own segmentation holds no operator geom
    r = ctx.renderer()
    op_ids = set(operator_geom_ids(r.env.world.model).tolist())
    t = len(ep.data["time"]) // 2
    r.set_frame(t)
    seg = r.env.world.cameras.segmentation(r.env.world.data, option=render_option(False))
    for view, ids in seg.items():
        assert not (set(np.unique(ids).tolist()) & op_ids), view
    ctx.close()


def test_replay_on_a_store_without_sim_states_names_what_is_missing(kin_episode, tmp_path):
    data = {k: v for k, v in kin_episode.data.items() if k not in ("qpos", "qvel")}
    src = tmp_path / "nostate.zarr"
    EpisodeStore.create(src).append(Episode(data, dict(kin_episode.meta)))
    r = subprocess.run([sys.executable, "-m", "benchmark", "preprocess", "--dataset", str(src), "--segmenter", "oracle",
                        "--inpainter", "replay", "--out", str(tmp_path / "out.zarr"), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert "qpos" in r.stderr and "qvel" in r.stderr
    assert not (tmp_path / "out.zarr").exists(), "nothing half-written is left behind"


def test_preprocess_cli_writes_a_new_store_and_reports_quality(kin_episode, tmp_path):
    src = tmp_path / "in.zarr"
    EpisodeStore.create(src).append(kin_episode)
    before = (src / "kinedex_manifest.json").read_bytes()
    out = tmp_path / "out.zarr"
    r = subprocess.run([sys.executable, "-m", "benchmark", "preprocess", "--dataset", str(src), "--segmenter", "oracle",
                        "--inpainter", "temporal", "--out", str(out), "--json"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["frames"] == kin_episode.length
    assert set(res["psnr_masked"]) == {"front", "wrist"} and all(np.isfinite(v) for v in res["psnr_masked"].values())
    assert res["mask_iou"]["front"] == pytest.approx(1.0, abs=0.2)
    assert (src / "kinedex_manifest.json").read_bytes() == before, "the input store is never modified"
    store = EpisodeStore.open(out)
    ep = store.get_episode(0)
    assert ep.data["front_rgb_inpainted"].shape == ep.data["front_rgb"].shape
    assert store.episode_meta(0)["extra"]["preprocess"]["inpainter"] == "temporal"
