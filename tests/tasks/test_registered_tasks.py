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
