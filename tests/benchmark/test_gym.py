"""Gymnasium users: ids registered on ``import benchmark`` (lazily, when gymnasium loads), with the
task's time limit as ``max_episode_steps``, and an env that passes gymnasium's own checker."""

import subprocess
import sys
import warnings

import gymnasium as gym
from gymnasium.utils.env_checker import check_env

import benchmark  # noqa: F401  (registers the ids)
from benchmark.sim.world import POLICY_HZ
from benchmark.tasks import TASKS


def test_gymnasium_make_works_after_import_benchmark_alone():
    code = ("import sys, benchmark\n"
            "light = 'gymnasium' not in sys.modules and 'mujoco' not in sys.modules\n"
            "import gymnasium as gym\n"
            "env = gym.make('kinedex/bottle_picking-xhand-v0', render=False)\n"
            "obs, info = env.reset(seed=0)\n"
            "print(light, env.spec.max_episode_steps, info['status'], env.action_space.shape[0])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    steps = int(round(TASKS.get("bottle_picking").Params().max_duration_s * POLICY_HZ))
    assert out == ["True", str(steps), "running", "23"]


def test_every_task_and_hand_has_an_id_with_the_tasks_time_limit():
    for name in TASKS.names():
        task = TASKS.get(name)
        for hand in task.hands:
            spec = gym.spec(f"kinedex/{name}-{hand}-v0")
            assert spec.max_episode_steps == int(round(task.Params().max_duration_s * POLICY_HZ))
            assert spec.kwargs == {"task": name, "hand": hand}


def test_a_registered_env_passes_gymnasiums_env_checker():
    env = gym.make("kinedex/free_object-xhand-v0", height=48, width=64)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)     # advice on unbounded Box spaces, not failures
            check_env(env.unwrapped, skip_render_check=False)
        obs, _ = env.reset(seed=1)
        assert obs["front_rgb"].shape == (48, 64, 3) and env.observation_space.contains(obs)
    finally:
        env.close()
