"""``free_object``: lift a small block off the table. The simplest task, used to test the world."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmark.sim.scene import TABLE_TOP

from .base import Phase, SceneState, Skill, Status, Task, TaskParams, register_task
from .common import GEOM, add_geom, add_object, set_free_pose, top_grasp, uniform, yaw_of


@dataclass
class FreeObjectParams(TaskParams):
    mass: float = 0.07              # kg, estimate for a 3x3x8 cm wooden block
    half: tuple = (0.015, 0.015, 0.04)  # half sizes, m
    lift_height: float = 0.08       # m above the table for success
    max_duration_s: float = 20.0


@register_task
class FreeObject(Task):
    name = "free_object"
    Params = FreeObjectParams
    description = "pick a 3x3x8 cm block up and hold it 8 cm above the table"

    def build(self, spec, hand):
        b = add_object(spec, "block", (0.5, 0, TABLE_TOP + self.params.half[2]))
        add_geom(b, "block", GEOM.mjGEOM_BOX, self.params.half, (0.85, 0.35, 0.2, 1), mass=self.params.mass)

    def bind(self, model):
        self.bid = model.body("block").id

    def reset(self, model, data, rng):
        xy = uniform(rng, (0.47, -0.04), (0.53, 0.04))
        set_free_pose(model, data, "block", (*xy, TABLE_TOP + self.params.half[2]), yaw=rng.uniform(-0.4, 0.4))
        self.lifted = False
        self.held_since = None

    def status(self, model, data, t):
        z = data.xpos[self.bid][2] - TABLE_TOP - self.params.half[2]
        if z > 0.03:
            self.lifted = True
        if self.lifted and z < 0.005:
            return Status.failure("dropped")
        if z > self.params.lift_height:
            self.held_since = t if self.held_since is None else self.held_since
            if t - self.held_since >= 0.5:
                return Status.success()
        else:
            self.held_since = None
        return Status.running()

    def perceive(self, model, data):
        return SceneState({"block": self.body_pose(model, data, "block")})

    def skill(self, scene: SceneState, hand) -> Skill:
        p = scene.objects["block"].pos
        yaw = yaw_of(scene.objects["block"].mat)
        yaw = (yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4          # the block is 4-fold symmetric
        rot = top_grasp(yaw)
        # pinch 1.5 cm above the centre: the opposed thumb reaches ~5 cm below the grasp centre
        grasp = p + np.array([0, 0, 0.015])
        close = np.array([1.0, 1.0, 1.0, 0.0, 0.0])
        f = np.array([4.0, 2.0, 2.0, 0.0, 0.0])
        return Skill([
            Phase("approach", grasp + [0, 0, 0.10], rot, tol=0.01),
            Phase("descend", grasp, rot, tol=0.006, speed=0.15),
            Phase("grasp", grasp, rot, closure=close, grip_force=f, hold_s=0.6),
            Phase("lift", grasp + [0, 0, 0.14], rot, closure=close, grip_force=f, speed=0.15, hold_s=1.0),
        ])
