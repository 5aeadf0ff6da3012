"""Third-party tasks and hands are found through real entry-point metadata (``kinedex_bench.tasks``,
``kinedex_bench.hands``: a ``*.dist-info`` folder on ``sys.path``, as ``pip install`` writes it) and
then work like the built-ins: the env, the gymnasium ids, the oracle."""

import sys
from pathlib import Path

import numpy as np
import pytest

import benchmark.env as E
from benchmark.sim.robots import HANDS, get_hand, urdf_path
from benchmark.tasks import TASKS
from collectors.oracle import run_oracle

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "task_hand_plugin"


@pytest.fixture
def installed(fake_install):
    fake_install("kinedex-heavy-block", EXAMPLE,
                 {"kinedex_bench.tasks": {"heavy_block": "kinedex_heavy_block:HeavyBlock"},
                  "kinedex_bench.hands": {"xhand_weak": "kinedex_heavy_block:XHAND_WEAK"}})
    TASKS.reload_entry_points()
    HANDS.reload_entry_points()
    yield
    TASKS.unregister("heavy_block")
    HANDS.unregister("xhand_weak")
    import gymnasium as gym

    for gid in [k for k in gym.registry if k.startswith("kinedex/heavy_block-")]:
        del gym.registry[gid]
    sys.modules.pop("kinedex_heavy_block", None)


def test_a_task_and_a_hand_plugin_load_through_entry_points_and_run(installed):
    assert TASKS.source("heavy_block") == "plugin:kinedex_heavy_block:HeavyBlock"
    assert HANDS.source("xhand_weak") == "plugin:kinedex_heavy_block:XHAND_WEAK"
    weak, xhand = get_hand("xhand_weak"), get_hand("xhand")
    assert [a.kp for a in weak.actuators] == [0.5 * a.kp for a in xhand.actuators]
    assert urdf_path("xhand_weak") == urdf_path("xhand") and urdf_path("xhand_weak", with_arm=False).is_file()
    env = E.make("heavy_block", hand="xhand_weak", render=False)
    try:
        assert env.world.hand.name == "xhand_weak" and env.task.params.mass == 0.30
        r = run_oracle(env, 0)
        assert r.success, r.status                     # the lift of free_object, with 300 g and weaker servos
        block = env.world.model.body("block").id
        assert env.world.model.body_subtreemass[block] == pytest.approx(0.30)
        assert np.isfinite(env.world.data.qpos).all()
    finally:
        env.close()
    assert "kinedex/heavy_block-xhand_weak-v0" in E.register_gym_ids()


def test_without_the_metadata_there_are_no_plugins():
    TASKS.reload_entry_points()
    HANDS.reload_entry_points()
    assert "heavy_block" not in TASKS.names() and "xhand_weak" not in HANDS.names()
