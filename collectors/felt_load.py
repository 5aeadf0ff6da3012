"""The load of a held object as the operator feels it, and the stop when it is one she did not
predict — for every collector whose operator feels the fingertip forces.

The kinesthetic teacher feels the held object's load through the robot hand strapped to hers; a
VR operator with a haptic glove (``operator.haptic_glove``) feels it on her fingertips, where the
glove renders the robot's fingertip forces. Either way a held object that meets something changes
the load at the fingertips (Johansson & Westling 1984: the unloading of the grip when an object
touches its support), and the operator stops the move. The prediction she compares it with is
:class:`~collectors.operator.load.LoadExpectation` (weight and inertia under her own planned
acceleration); the two collectors differ only in the latencies:

* ``load_delay_s`` — from the robot's contact to her feeling it: the reflex latency, plus the
  glove's latency for the glove;
* ``acc_delay_s`` — from her motor command to the felt load it causes: ``load_delay_s`` plus the
  command path (0 when her hand moves the robot hand directly), so that the planned acceleration
  and the load it produced are compared at the same instant.

:meth:`FeltLoad.sense` runs in the world's 100 Hz control hook (the true load at the world's
time); :meth:`FeltLoad.command` with every operator tick (her planned acceleration at her time);
:meth:`FeltLoad.unexpected` at her time.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .operator.load import LoadExpectation, known_mass
from .operator.perception import DelayBuffer


def _in_subtree(m: mujoco.MjModel, b: int, root: int) -> bool:
    while b > 0:
        if b == root:
            return True
        b = int(m.body_parentid[b])
    return False


def hand_geoms(m: mujoco.MjModel, palm: int) -> np.ndarray:
    """(ngeom,) bool: the geoms of the robot hand (the palm body's subtree)."""
    bodies = {b for b in range(m.nbody) if _in_subtree(m, b, palm)}
    return np.array([m.geom_bodyid[g] in bodies for g in range(m.ngeom)])


class FeltLoad:
    """The held object's load (N, world) as felt, and the unexpected-load test (module docstring)."""

    def __init__(self, world, params, load_delay_s: float, acc_delay_s: float):
        m = world.model
        self.world, self.p = world, params
        self.hand_geom = hand_geoms(m, m.body(world.hand.palm_body).id)
        bid = m.geom_bodyid
        self.movable_geom = (m.body_weldid[bid] != 0) & (m.body_mocapid[m.body_weldid[bid]] < 0)
        self.felt = DelayBuffer(load_delay_s)
        self.acc = DelayBuffer(acc_delay_s)
        self.model = LoadExpectation(params.collision_detect_n, known_mass(world.task.perceive(m, world.data).values))
        self.stops = 0
        self._f6 = np.zeros(6)

    def held_load(self, d) -> np.ndarray:
        """The load of what the hand holds (N, world): the net contact force that movable objects
        (not welded to the world, not mocap fixtures) exert on the robot hand, on its pads and on
        every other link. The squeeze is internal to the grip and cancels; what is left is the
        object's weight and inertia (downward, ``m (g - a)``) plus whatever else pushes on it. (The
        pads alone would miss the share a link or the palm takes: a bottle's cap pressed by the
        finger roots.)"""
        m = self.world.model
        hg, mov = self.hand_geom, self.movable_geom
        load = np.zeros(3)
        for i in range(d.ncon):
            c = d.contact[i]
            a, b = hg[c.geom1], hg[c.geom2]
            if a == b or not (mov[c.geom2] if a else mov[c.geom1]):
                continue
            mujoco.mj_contactForce(m, d, i, self._f6)
            f = c.frame.reshape(3, 3).T @ self._f6[:3]     # world force of geom1 on geom2
            load += f if b else -f
        return load

    def sense(self, t: float, d) -> None:
        """World side, every control tick: the true held load at world time ``t``."""
        self.felt.push(float(t), self.held_load(d))

    def hook(self, world) -> None:
        """The world's control hook: :meth:`sense` at the world's time."""
        self.sense(world.data.time, world.data)

    def command(self, t: float, acc) -> None:
        """Operator side, every tick: her planned hand acceleration (m/s^2, world) at her time ``t``."""
        self.acc.push(float(t), np.asarray(acc, dtype=float))

    @property
    def residual(self) -> np.ndarray:
        """The unexpected part of the load (N, world) when :meth:`unexpected` last answered True."""
        return self.model.residual

    def unexpected(self, t: float, human) -> bool:
        """At the operator's time ``t``: the load felt (averaged over ``contact_integration_ms``)
        departs by more than ``collision_detect_n`` from the one she predicts. Phases that work the
        held part against a resistance (``Phase.meta["press"]``, pressed into a socket;
        ``meta["thread"]``, turned on its thread, which fixes where the part is: the pads carry the
        thread's reaction, not the part's weight) are exempt, and so is everything while nothing is
        held. A True is counted in ``stops``."""
        ph = getattr(human, "phase", None)
        if ph is None or not getattr(human, "held", False) or ph.meta.get("press") or ph.meta.get("thread") \
                or not len(self.felt) or not len(self.acc):
            self.model.reset()
            return False
        felt = self.felt.mean(t, 1e-3 * self.p.contact_integration_ms)
        if self.model.check((id(human.skill), human.index), felt, self.acc.get(t)):
            self.stops += 1
            return True
        return False


__all__ = ["FeltLoad", "hand_geoms"]
