"""Private helper of the tasks: the hand's reach table (where each pad is along the grasp
synergy), the simulated operator's knowledge of their own hand. Kinematics only: no scene state."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from benchmark.sim.robots import HandSpec


@dataclass
class HandReach:
    """Where each fingertip pad is along the grasp synergy, in the tcp frame: ``pos[f, i]`` is
    the centre of finger ``f``'s pad face at closure ``closures[i]`` (the pad's contact patch),
    ``normal[f, i]`` its outward normal. Computed once per hand (and grid size) from the compiled
    model with :meth:`of`."""

    closures: np.ndarray      # (n,)
    pos: np.ndarray           # (5, n, 3)
    normal: np.ndarray        # (5, n, 3)

    @classmethod
    def of(cls, model: mujoco.MjModel, hand: HandSpec, n: int = 101) -> HandReach:
        """The table of ``hand`` on ``n`` closures from 0 to 1 (cached per hand and ``n``)."""
        key = (hand.name, n)
        if key in _CACHE:
            return _CACHE[key]
        from benchmark.sim.robots import FINGERS, panda

        from .base import closure_to_ctrl
        d = mujoco.MjData(model)
        for name, q in zip(panda.JOINT_NAMES, panda.HOME):
            d.qpos[model.jnt_qposadr[model.joint(name).id]] = q
        tcp = model.site("tcp").id
        pads = [model.site(f"pad_{f}").id for f in FINGERS]
        cs = np.linspace(0.0, 1.0, n)
        pos = np.zeros((len(FINGERS), n, 3))
        nor = np.zeros((len(FINGERS), n, 3))
        for i, c in enumerate(cs):
            for a, q in zip(hand.actuators, closure_to_ctrl(hand, np.full(5, c))):
                d.qpos[model.jnt_qposadr[model.joint(a.joint).id]] = q
            for joint, src, k, off in hand.couplings:
                d.qpos[model.jnt_qposadr[model.joint(joint).id]] = (
                    k * d.qpos[model.jnt_qposadr[model.joint(src).id]] + off)
            mujoco.mj_kinematics(model, d)
            R = d.site_xmat[tcp].reshape(3, 3)
            for f, sid in enumerate(pads):
                pos[f, i] = R.T @ (d.site_xpos[sid] - d.site_xpos[tcp])
                nor[f, i] = R.T @ d.site_xmat[sid].reshape(3, 3)[:, 0]
        _CACHE[key] = cls(cs, pos, nor)
        return _CACHE[key]

    def world(self, tcp_pos, tcp_rot) -> tuple[np.ndarray, np.ndarray]:
        """Pad centres and normals in the world for a tcp pose: (5, n, 3) each."""
        return np.asarray(tcp_pos) + self.pos @ np.asarray(tcp_rot).T, self.normal @ np.asarray(tcp_rot).T

    def pad_point(self, f: int, closure: float, tcp_pos, tcp_rot) -> np.ndarray:
        """Finger ``f``'s pad centre (world) at a closure (interpolated)."""
        p = np.array([np.interp(closure, self.closures, self.pos[f, :, k]) for k in range(3)])
        return np.asarray(tcp_pos) + np.asarray(tcp_rot) @ p

    def contact_closure(self, tcp_pos, tcp_rot, sdf: Callable[[np.ndarray], np.ndarray],
                        margin: float = 0.0, interpolate: bool = True) -> np.ndarray:
        """Per finger, the first closure at which its pad centre reaches the surface given by
        the signed distance ``sdf(points (..., 3)) -> (...)`` (m, negative inside), shifted by
        ``margin`` (m, positive = stop that far outside); 1.0 where it never does.
        ``interpolate=False``: the last grid closure before the crossing instead (never past it)."""
        p, _ = self.world(tcp_pos, tcp_rot)
        d = sdf(p) - margin                               # (5, n)
        out = np.ones(len(p))
        for f in range(len(p)):
            hit = np.flatnonzero(d[f] <= 0.0)
            if len(hit):
                i = hit[0]
                if i == 0:
                    out[f] = 0.0
                elif not interpolate:
                    out[f] = self.closures[i - 1]
                else:   # linear interpolation between the grid points around the crossing
                    d0, d1 = d[f, i - 1], d[f, i]
                    out[f] = self.closures[i - 1] + (self.closures[i] - self.closures[i - 1]) * d0 / (d0 - d1)
        return out


_CACHE: dict[tuple[str, int], HandReach] = {}


def hand_reach(model: mujoco.MjModel, hand: HandSpec, n: int = 101) -> HandReach:
    """The :class:`HandReach` table of ``hand`` (cached per hand), from kinematics only."""
    return HandReach.of(model, hand, n)


__all__ = ["HandReach", "hand_reach"]
