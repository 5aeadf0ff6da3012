"""Recorded simulator states re-render the recorded frames exactly, and the operator can be hidden:
the contract the preprocessing stage's oracle segmenter and replay inpainter rely on."""

import numpy as np
import pytest

from benchmark.dataset import EpisodeStore
from benchmark.preprocess.base import MissingSimStateError, PreprocessContext
from benchmark.tasks import TASKS
from collectors import make_collection_env, make_collector
from collectors.replay import SimReplayContext, episode_renderer

from .conftest import H, W

TASKS_REPLAYED = [t for t in ("free_object", "bottle_picking") if t in TASKS]


@pytest.fixture(scope="module", params=TASKS_REPLAYED)
def stored(request, tmp_path_factory):
    task = request.param
    c = make_collector("kinesthetic", max_demo_s=1.5)
    env = make_collection_env(c, task, "inspire", H, W)
    ep = c.collect(env, task, 1)
    env.close()
    path = tmp_path_factory.mktemp("replay") / "store"
    EpisodeStore.create(path).append(ep)
    return EpisodeStore.open(path).get_episode(0)        # through the store: what preprocessing sees


def test_rerender_reproduces_the_stored_frames_bit_identically(stored):
    r = episode_renderer(stored.meta, stored)
    for view in ("front", "wrist"):
        again = r.render_all(view, operator=True)
        assert again.dtype == np.uint8 and again.shape == stored.data[f"{view}_rgb"].shape
        assert np.array_equal(again, stored.data[f"{view}_rgb"]), view
        assert np.array_equal(r.operator_masks(view), stored.data[f"operator_mask_{view}"])
    i = len(stored.data["time"]) // 2
    assert np.array_equal(r.render(i, "front"), stored.data["front_rgb"][i])      # random access
    r.close()


def test_clean_render_differs_only_under_the_operator(stored):
    ctx = SimReplayContext(stored)
    assert isinstance(ctx, PreprocessContext)
    assert tuple(ctx.views) == ("front", "wrist") and ctx.seed == stored.meta["seed"]
    for view in ctx.views:
        frames, mask = stored.data[f"{view}_rgb"], ctx.operator_mask(view)
        clean = ctx.render_clean(view)
        assert clean.shape == frames.shape and clean.dtype == np.uint8 and mask.dtype == np.bool_
        assert mask.any()
        assert np.array_equal(clean[~mask], frames[~mask])          # outside the mask: untouched
        assert np.mean(np.any(clean[mask] != frames[mask], axis=-1)) > 0.9   # under it: the scene behind
    ctx.close()


def test_missing_states_are_refused_with_the_reason():
    from benchmark.dataset import Episode

    ep = Episode({"front_rgb": np.zeros((2, H, W, 3), np.uint8)}, {"success": True, "collector": "kinesthetic"})
    with pytest.raises(MissingSimStateError, match="qpos"):
        SimReplayContext(ep).render_clean("front")
