"""Every registered task, automatically: reset + 50 steps without NaN on 3 seeds and every hand it
supports (doing nothing never succeeds), a perceivable scene and a skill with phases. Adding a task
needs no new test code."""

import numpy as np
import pytest

import benchmark.env as E
from benchmark.tasks import TASKS, SceneState, Skill

CASES = [(t, h) for t in TASKS.names() for h in TASKS.get(t).hands]


@pytest.mark.parametrize("task,hand", CASES)
def test_task_resets_and_steps_without_nan(task, hand):
    env = E.make(task, hand=hand, render=False)
    starts = []
    for seed in (0, 1, 2):
        obs, info = env.reset(seed=seed)
        assert info["status"] == "running"
        starts.append(env.world.data.qpos.copy())
        hold = np.concatenate([obs["ee_pose"], env.hand.open_ctrl, np.zeros(5)])
        for _ in range(50):
            obs, _, terminated, truncated, info = env.step(hold)
            assert np.all(np.isfinite(env.world.data.qpos)) and np.all(np.isfinite(obs["tactile"]))
            assert info["status"] != "sim_error"
            assert info["status"] != "success", "holding the open hand still must never complete a task"
            if terminated or truncated:
                break
        scene = env.task.perceive(env.world.model, env.world.data)
        assert isinstance(scene, SceneState) and scene.objects
        skill = env.task.skill(scene, env.hand)
        assert isinstance(skill, Skill) and len(skill) > 0
    assert not np.array_equal(starts[0], starts[1]), "seeds must randomise the scene"


@pytest.mark.parametrize("task", TASKS.names())
def test_task_parameters_are_documented_fields(task):
    cls = TASKS.get(task)
    params = cls.Params()
    assert params.max_duration_s > 0
    with pytest.raises(ValueError, match="valid"):
        cls(not_a_parameter=1)
    assert cls.description, f"{task} needs a one-line description"


def test_a_status_and_its_label_round_trip():
    from benchmark.tasks import Status

    for s in (Status.running(), Status.success(), Status.failure("cup_crushed")):
        assert Status.of(s.label) == s
    assert Status.of("dropped").state == "failure" and Status.of("dropped").done


@pytest.mark.parametrize("task", TASKS.names())
def test_object_state_is_the_scene_as_a_vector(task):
    """``object_state`` (the policies' ``state`` mode): per object its position and the first two
    columns of its rotation matrix (an axisymmetric object: its axis), then the task's values, with
    the size the observation space says."""
    env = E.make(task, hand=TASKS.get(task).hands[0], render=False)
    obs, _ = env.reset(seed=3)
    scene = env.task.perceive(env.world.model, env.world.data)
    v = obs["object_state"]
    sym = env.task.axisymmetric
    assert set(sym) <= set(scene.objects)
    n = sum(6 if name in sym else 9 for name in scene.objects) + len(scene.values)
    assert v.shape == env.observation_space["object_state"].shape == (n,)
    assert env.observation_space.contains(obs)
    i = 0
    layout = env.task.state_layout(env.world.model, env.world.data)   # where each position starts
    assert len(layout) == len(scene.objects)
    for j, (name, pose) in enumerate(scene.objects.items()):
        k = 1 if name in sym else 2   # rotation columns: the symmetry axis only, or the first two
        assert layout[j] == i
        pos, cols = v[i: i + 3], v[i + 3: i + 3 + 3 * k].reshape(k, 3)
        np.testing.assert_allclose(pos, pose.pos, atol=1e-6)
        np.testing.assert_allclose(cols @ cols.T, np.eye(k), atol=1e-5)   # orthonormal columns
        np.testing.assert_allclose(cols, (pose.mat[:, 2:] if k == 1 else pose.mat[:, :2]).T, atol=1e-6)
        i += 3 + 3 * k
    np.testing.assert_allclose(v[i:], list(scene.values.values()), atol=1e-6)
    obs, *_ = env.step(np.concatenate([obs["ee_pose"], env.hand.open_ctrl, np.zeros(5)]))
    assert obs["object_state"].shape == v.shape
