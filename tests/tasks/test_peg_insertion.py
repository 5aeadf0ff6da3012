"""peg_insertion: the holes' clearance as real geometry, the success check, a peg off the table,
one oracle episode. Pegs are placed directly with ``set_free_pose``; the arm stays at home."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import benchmark.env as E
from benchmark.sim.geometry import axis_angle_mat, mat_to_quat
from benchmark.sim.scene import TABLE_TOP
from benchmark.tasks.common import set_free_pose
from benchmark.tasks.peg_insertion import N_PEGS
from collectors.oracle import run_oracle


@pytest.fixture(scope="module")
def env():
    e = E.make("peg_insertion", hand="xhand", render=False)
    yield e
    e.close()


def _times_out(task: str) -> str:
    """Status after an episode of 0.5 s in which the robot only holds still."""
    e = E.make(task, hand="xhand", render=False, task_params={"max_duration_s": 0.5})
    e.reset(seed=0)
    w = e.world
    hold = np.concatenate([w.ee_pose(), w.hand.open_ctrl, np.zeros(5)])
    info = {"status": "running"}
    for _ in range(10):
        _, _, terminated, truncated, info = e.step(hold)
        if terminated or truncated:
            break
    e.close()
    return info["status"]


def _settle(env, seconds: float) -> str:
    status = "running"
    for _ in range(int(round(seconds * 10))):
        status = env.world.advance()
        if status != "running":
            break
    return status


def _drop_over_hole(env, k: int, hole: int, offset=(0.0, 0.0), height: float = 0.01):
    t = env.task
    xy = t.holes[hole] + np.asarray(offset)
    set_free_pose(env.world.model, env.world.data, f"peg{k}", (*xy, t.board_top + height + t.params.peg_length / 2))


def test_hole_clearance_is_geometry(env):
    """Rays from a hole's axis meet its walls at the peg radius + 1.5 mm in all four directions; a
    peg centred over a hole drops to the bottom, one off by more than its radius stays on top."""
    env.reset(seed=0)
    t, m, d = env.task, env.world.model, env.world.data
    assert t.hole_half - t.params.peg_radius == pytest.approx(0.0015)
    geomid = np.zeros(1, dtype=np.int32)
    for hole in range(N_PEGS):
        start = np.array([*t.holes[hole], t.board_top - t.params.hole_depth / 2])
        for ang in t.board_yaw + np.arange(4) * np.pi / 2:                # towards the four walls
            v = np.array([np.cos(ang), np.sin(ang), 0.0])
            dist = mujoco.mj_ray(m, d, start, v, None, 1, -1, geomid)
            assert m.geom(geomid[0]).name.startswith("board")
            assert dist == pytest.approx(t.hole_half, abs=1e-4)
    _drop_over_hole(env, 0, 1)
    _drop_over_hole(env, 1, 2, offset=(0.0, t.params.peg_radius + t.hole_half))
    _settle(env, 0.8)
    assert t.peg_bottom(d, 0)[2] == pytest.approx(TABLE_TOP, abs=0.002)          # at the hole's bottom
    assert t.peg_bottom(d, 1)[2] > t.board_top - 0.002                           # on the board
    filled = t.inserted(d)
    assert filled[1] and not filled[2]


def test_all_four_inserted_is_success(env):
    env.reset(seed=0)
    for k in range(N_PEGS - 1):
        _drop_over_hole(env, k, k)
    assert _settle(env, 0.8) == "running"                                         # three of four
    _drop_over_hole(env, N_PEGS - 1, N_PEGS - 1)
    assert _settle(env, 0.8) == "success"


def test_shallow_or_tilted_peg_is_not_inserted(env):
    env.reset(seed=0)
    t, d = env.task, env.world.data
    q = mat_to_quat(axis_angle_mat((1, 0, 0), np.radians(60)))
    set_free_pose(env.world.model, env.world.data, "peg0", (*t.holes[0], t.board_top + 0.02), quat=q)
    _settle(env, 0.8)
    assert not t.inserted(d)[0]


def test_peg_off_the_table_is_dropped(env):
    env.reset(seed=0)
    set_free_pose(env.world.model, env.world.data, "peg2", (0.55, 0.75, 0.1))      # beyond the table's edge
    assert _settle(env, 1.0) == "peg_dropped"


def test_running_out_of_time_is_timeout():
    assert _times_out("peg_insertion") == "timeout"


def test_oracle_inserts_all_pegs(env):
    r = run_oracle(env, 2)
    assert r.status == "success"
    assert env.task.inserted(env.world.data).all()
