"""Tessellation of round primitives by image size: the fewest slices whose polygon stays within a
pixel of the circle, checked with the sagitta formula."""

import numpy as np
import pytest

from benchmark.sim.cameras import DEFAULT_SLICES, DEFAULT_STACKS, tessellation


@pytest.mark.parametrize("hw", [(32, 48), (48, 64), (96, 128), (240, 320)])
def test_the_polygon_of_a_full_height_primitive_stays_within_a_pixel(hw):
    n, stacks = tessellation(*hw)
    r = min(hw) / 2

    def sagitta(k):
        return r * (1 - np.cos(np.pi / k))
    assert sagitta(n) <= 1.0 + 1e-9
    assert n == DEFAULT_SLICES or sagitta(n - 1) > 1.0, "the fewest such slices"
    assert 4 <= stacks <= DEFAULT_STACKS and stacks >= n * DEFAULT_STACKS / DEFAULT_SLICES - 1e-9


def test_large_images_keep_mujocos_default():
    assert tessellation(480, 640) == (DEFAULT_SLICES, DEFAULT_STACKS)
    assert tessellation(48, 64)[0] < DEFAULT_SLICES


def test_a_world_renders_with_the_tessellation_of_its_image_size():
    from benchmark.sim.world import World, WorldConfig
    from benchmark.tasks import make_task

    w = World(make_task("free_object"), WorldConfig(height=48, width=64))
    w.reset(0)
    assert w.observe()["front_rgb"].shape == (48, 64, 3)       # the cameras are made on first use
    assert (w.model.vis.quality.numslices, w.model.vis.quality.numstacks) == tessellation(48, 64)
