"""Probes that read a rollout's geometry: how close the policy's fingers came to the object."""

from __future__ import annotations

import mujoco
import numpy as np


class ApproachProbe:
    """How close do the fingers get to an object? Per call: the smallest surface distance (m, by
    ``mj_geomDistance``, capped at ``distmax``) between the collision geoms of the hand's fingertip
    links (``hand.tip_bodies``) and those of ``body``, and how far (m) the body has risen above its
    height at the first call."""

    def __init__(self, model, body: str, tip_bodies, distmax: float = 1.0):
        def geoms(bodies):
            ids = {model.body(b).id for b in bodies}
            return [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in ids
                    and (model.geom_contype[g] or model.geom_conaffinity[g])]

        self.bid, self.distmax = model.body(body).id, float(distmax)
        self.tips, self.obj = geoms(tip_bodies), geoms([body])
        if not self.tips or not self.obj:
            raise ValueError(f"no collision geoms on the fingertips or on {body!r}")
        self.z0: float | None = None
        self._fromto = np.zeros(6)

    def __call__(self, model, data) -> tuple[float, float]:
        z = float(data.xpos[self.bid][2])
        self.z0 = z if self.z0 is None else self.z0
        gap = min(mujoco.mj_geomDistance(model, data, a, b, self.distmax, self._fromto)
                  for a in self.tips for b in self.obj)
        return float(gap), z - self.z0
