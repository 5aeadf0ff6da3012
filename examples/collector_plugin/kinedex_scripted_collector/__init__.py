"""An example third-party collector for kinedex-bench: the privileged oracle's plan with added
motor noise on the commanded tcp position (a "scripted" demonstrator that is not perfect).

It is found through the entry point declared in this package's ``pyproject.toml``::

    [project.entry-points."kinedex_bench.collectors"]
    scripted = "kinedex_scripted_collector:ScriptedCollector"

and then works everywhere a built-in does (``kinedex-bench list collectors``,
``kinedex-bench collect --collector scripted ...``, the pipeline's profiles).
"""

from __future__ import annotations

import numpy as np

from benchmark.dataset import Episode
from collectors.base import Collector
from collectors.oracle import command_to_action
from collectors.recording import Recorder, build_meta
from collectors.runner import SkillRunner


class ScriptedCollector(Collector):
    """The oracle's skill runner with Gaussian noise (``noise_m``, m, per axis and step) on the
    commanded tcp position. Parameters: ``noise_m`` (default 0.002)."""

    name = "scripted"
    PARAMS = {"noise_m": 0.002}

    def collect(self, env, task_name: str, seed: int) -> Episode:
        self._check_env(env, task_name)
        rng = np.random.default_rng(seed)
        obs, _ = env.reset(seed=seed)
        w = env.world
        rec = Recorder(env)              # no operator bodies: nothing to mask
        rec.start()
        rec.frame(-1)
        p, r = w.arm.ee_pose(w.data)
        runner = SkillRunner(env.task.skill(env.task.perceive(w.model, w.data), w.hand), w.hand, p, r)
        actions, status = [], "running"
        force = np.zeros(5)
        while status == "running":
            p, r = w.arm.ee_pose(w.data)
            cmd = runner.step(env.task.perceive(w.model, w.data), p, r, force)
            cmd.pos = cmd.pos + rng.normal(0.0, self.params["noise_m"], 3)
            action = command_to_action(env, cmd)
            status = w.step(action)
            obs = rec.frame(cmd.phase)
            force = obs["fingertip_force"][:, 0]
            actions.append(action)
            if status == "running" and (w.time >= env.task.params.max_duration_s
                                        or (self.max_demo_s is not None and w.time >= self.max_demo_s)):
                status = "timeout" if self.max_demo_s is None else "capped"
        actions.append(actions[-1])                      # frame t -> the action taken after it
        success = status == "success"
        meta = build_meta(env, self, task_name, seed, success, status, w.time, {"noise_m": self.params["noise_m"]},
                          rec)
        return Episode(rec.arrays(np.asarray(actions)), meta)
