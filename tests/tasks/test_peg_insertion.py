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


def _scene(t: float, end_xy=(0.0, 0.0), end_z: float = 0.001, length: float = 0.08):
    """Peg 0 upright, its lower end at ``end_xy`` (m, from the hole at the origin) ``end_z`` above
    the board's top (z 0), the hand 12 mm under the peg's top."""
    from benchmark.tasks.base import Pose, SceneState
    up = np.array([1.0, 0.0, 0.0, 0.0])
    peg = np.array([*end_xy, end_z + length / 2])
    return SceneState({"peg0": Pose(peg, up), "hole0": Pose(np.zeros(3), up),
                       "hand": Pose(peg + [0.0, 0.0, length / 2 - 0.012], up)}, {}, t)


def test_search_spiral_has_its_pitch_and_speed_whoever_calls_it_how_often():
    """The seat's search point runs along r = pitch theta / 2 pi at ``speed`` from when the peg end
    rests on the face, the same at 10 Hz (an operator's looks) and at 100 Hz (the oracle's steps),
    and the rings are closer than twice the clearance, so no place round the hole is skipped."""
    from benchmark.tasks.peg_insertion import PegSearch, PegServo

    def path(rate: float) -> np.ndarray:
        s = PegSearch(PegServo(0, np.zeros(3), 0.08), sink=0.006)
        out = []
        for t in np.arange(0.0, 3.0, 1.0 / rate):
            pos, _ = s(_scene(t))
            out.append((t, *pos[:2]))
        return np.array(out)

    slow, fast = path(10.0), path(100.0)
    s = PegSearch(PegServo(0, np.zeros(3), 0.08), sink=0.006)
    s(_scene(0.0))
    ts = np.linspace(0.5, 12.5, 2000)
    p = np.array([s.spiral(t) for t in ts])
    r = np.hypot(p[:, 0], p[:, 1])
    theta = 2 * np.pi * r / s.pitch                     # the angle that radius has on the spiral
    assert np.allclose(p, r[:, None] * np.c_[np.cos(theta), np.sin(theta)], atol=1e-6)
    assert s.pitch < 2 * 0.0015
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(ts)
    assert np.median(speed) == pytest.approx(s.speed, rel=0.1)
    assert s.r_max - s.pitch < r.max() <= s.r_max      # out to r_max in 12.5 s ...
    assert np.hypot(*s.spiral(13.0)) < 0.001           # ... and round again
    # the targets at the common instants agree (the hand's position held fixed across calls)
    common = slow[:, 0]
    fast_at = fast[np.searchsorted(fast[:, 0], common - 1e-9)]
    assert np.abs(fast_at[:, 1:] - slow[:, 1:]).max() < 1e-6
    assert np.ptp(slow[:, 1]) > 0.003          # it does move: a few mm across


def test_search_stops_once_the_peg_has_dropped_into_the_hole():
    """While the peg end rests on the face the target circles the hole and done is false; once it
    is seen ``drop`` below the face the target is the hand where it is, however deep the peg went
    (never pulled back up), and done is true."""
    from benchmark.tasks.peg_insertion import PegSearch, PegServo

    s = PegSearch(PegServo(0, np.zeros(3), 0.08), sink=0.006)
    high, _ = s(_scene(0.0, end_z=0.02))                    # still above the board: no search yet
    assert np.allclose(high[:2], 0.0) and s.t_rest is None
    s(_scene(0.1))
    moved, _ = s(_scene(1.0))
    assert np.hypot(*moved[:2]) > 0.001 and not s.done(None)
    assert moved[2] == pytest.approx(-0.006 + 0.08 - 0.012, abs=1e-9)      # aimed sink into the hole
    deep = _scene(1.1, end_xy=(0.0012, -0.0005), end_z=-0.02)               # slid 20 mm in, past the sink
    dropped, _ = s(deep)
    assert s.done(None)
    assert dropped == pytest.approx(deep.objects["hand"].pos, abs=1e-12)


def test_a_replan_leaves_the_pegs_already_home_alone(env):
    """The skill planned with holes 0 and 2 filled has no phase for pegs 0 and 2 (a retry's re-plan
    would otherwise run their release, opening the hand on the peg it holds)."""
    env.reset(seed=0)
    t, m, d = env.task, env.world.model, env.world.data
    for k in (0, 2):
        _drop_over_hole(env, k, k)
    _settle(env, 0.8)
    scene = t.perceive(m, d)
    assert [scene.values[f"hole{k}_filled"] for k in range(N_PEGS)] == [1.0, 0.0, 1.0, 0.0]
    names = [ph.name for ph in t.skill(scene, env.world.hand).phases]
    assert names and {n[-1] for n in names} == {"1", "3"}
    assert "release1" in names and "release0" not in names
