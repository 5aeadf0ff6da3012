"""What the operator expects to feel of what she holds: the expected-load model.

A person carrying an object predicts its load at the fingers from her own motor command: grip
force rises and falls in phase with the load of a hand-held object as it is moved, with no lag,
so it is set from an internal model of the object and the planned arm movement, not from the
felt load (Johansson & Westling, Exp Brain Res 56:550 (1984) and 66:141 (1987); Flanagan & Wing,
J Neurosci 17:1519 (1997), "The role of internal models in motion planning and control: evidence
from grip force adjustments during movements of hand-held loads"). Only the part of the felt load
she did not predict makes her stop (:meth:`collectors.felt_load.FeltLoad.unexpected`).

The prediction, all in world coordinates (N, kg, m/s^2)::

    expected = m_hat (g - a)          g = (0, 0, -9.81), a = the planned hand acceleration

the load a freely held mass ``m_hat`` puts on the fingers (the pads carry its weight and its
inertia; the squeeze is internal and cancels). ``a`` is the operator's own planned acceleration
(the efference copy, ``HumanCommand.acc``) delayed like the felt load, so the two are compared
at the same instant: Flanagan & Wing show the prediction is made from the motor command (grip
force anticipates the load, it does not follow it). The measured tcp acceleration would be a
sensed signal with the same latency as the load itself, and a twice-differentiated one.

``m_hat`` is what the operator knows: a mass the task tells her (``SceneState.values`` ending in
``_mass``: a familiar object whose weight she predicts from its look, Gordon et al., J
Neurophysiol 69:1789 (1993)), otherwise learnt on the first lift: during the first phase an
object is held (the loading phase) any load along gravity and inertia is accepted and the mass it
implies is kept at the end of that phase. Johansson & Westling (Exp Brain Res 71:59, 1988) show
the forces re-programmed after a single lift of a new weight; Flanagan & Wing 1997 adaptation
within a few lifts; one lift is the short end.

Loading and unloading: when a phase begins with the object still on its support (the lift),
the load rises from what is felt then to the prediction as the object leaves it (the loading
phase of Johansson & Westling 1984): the expected residual ``felt - expected`` lies anywhere on
the segment from the residual at the phase's start to zero. A load beyond it by more than
``collision_detect_n`` is unexpected (the object touches something: its support takes some of
the weight, an obstacle pushes).

Slosh (``bottle_picking``: the first sloshing mode, a pendulum of mass ``m1`` ≈ 37 g at 3.9 Hz)
is a load she cannot predict in detail. Its size is bounded by the physics: the pendulum's force
on the bottle deviates from its static weight by at most ``m1 g theta_max`` sideways (``m1 L
theta omega^2``, ``L omega^2 = g``) and ``m1 g theta_max^2`` along the string, 0.22 N and 0.13 N
for a full 0.6 rad swing: below the 1 N detection threshold, so no band is added; the felt load
is averaged over ``contact_integration_ms`` like every felt contact force, which also smooths the
contact chatter of the pads.
"""

from __future__ import annotations

import numpy as np

G = 9.81
G_VEC = np.array([0.0, 0.0, -G])   # m/s^2, world


def expected_load(mass_kg: float, acc) -> np.ndarray:
    """Load (N, world) a freely held mass ``mass_kg`` puts on the fingers while the hand
    accelerates at ``acc`` (m/s^2, world): ``m (g - a)`` (weight plus inertia)."""
    return float(mass_kg) * (G_VEC - np.asarray(acc, dtype=float))


def mass_from_load(felt, acc) -> float:
    """The mass (kg, >= 0) a felt load (N, world) implies at hand acceleration ``acc`` (m/s^2):
    the felt load's component along ``g - a`` over ``|g - a|``."""
    ga = G_VEC - np.asarray(acc, dtype=float)
    return max(0.0, float(np.dot(felt, ga)) / max(float(np.dot(ga, ga)), 1e-9))


def distance_to_segment(x, a, b) -> float:
    """Euclidean distance from point ``x`` to the segment ``a``-``b``."""
    x, a, b = (np.asarray(v, dtype=float) for v in (x, a, b))
    ab = b - a
    den = float(np.dot(ab, ab))
    s = 0.0 if den < 1e-18 else float(np.clip(np.dot(x - a, ab) / den, 0.0, 1.0))
    return float(np.linalg.norm(x - (a + s * ab)))


def unexpected(felt, expected, start_residual, threshold_n: float) -> bool:
    """True when the felt load (N) departs from the expected one by more than ``threshold_n``
    beyond the transition from the phase's start (residual ``start_residual``) to the prediction
    (residual 0)."""
    r = np.asarray(felt, dtype=float) - np.asarray(expected, dtype=float)
    return distance_to_segment(r, start_residual, np.zeros(3)) > threshold_n


def known_mass(values: dict) -> float | None:
    """A mass the task tells the operator (``SceneState.values``, key ``<object>_mass``, kg); None
    when there is none or several."""
    masses = [float(v) for k, v in values.items() if k.endswith("_mass")]
    return masses[0] if len(masses) == 1 else None


class LoadExpectation:
    """Per attempt: the operator's mass estimate and the start of the running phase.

    ``check(key, felt, acc)`` per tick while something is held, with the phase's identity ``key``,
    the felt load (N, world) and the planned acceleration of the same instant (m/s^2). While the
    mass is unknown the first such phase is the loading phase: any load along gravity and inertia
    is accepted and the mass it implies is kept when the phase ends. Returns True for an
    unexpected load (the felt state is then what she expects from there on)."""

    def __init__(self, threshold_n: float, mass_kg: float | None = None):
        self.threshold = float(threshold_n)
        self.mass = mass_kg
        self._key = None
        self._ref = np.zeros(3)
        self._learning: float | None = None

    def reset(self) -> None:
        """Nothing held: forget the phase (a learning in progress is kept at its last value)."""
        self._finish_learning()
        self._key = None

    def _finish_learning(self) -> None:
        if self._learning is not None:
            self.mass, self._learning = self._learning, None

    def check(self, key, felt, acc) -> bool:
        felt = np.asarray(felt, dtype=float)
        if key != self._key:
            self._finish_learning()
            self._key = key
            if self.mass is None:
                self._learning = mass_from_load(felt, acc)
            self._ref = felt - (self._expected(acc) if self._learning is None else expected_load(self._learning, acc))
            return False
        if self._learning is not None:
            # the loading phase: the load along gravity and inertia is the mass she learns; what
            # else is felt must stay within the transition from the phase's start, as after it
            self._learning = mass_from_load(felt, acc)
            if unexpected(felt, expected_load(self._learning, acc), self._ref, self.threshold):
                self._ref = felt - expected_load(self._learning, acc)
                return True
            return False
        if unexpected(felt, self._expected(acc), self._ref, self.threshold):
            self._ref = felt - self._expected(acc)
            return True
        return False

    @property
    def residual(self) -> np.ndarray:
        """The felt load (N, world) beyond the expected one when :meth:`check` last answered True
        (the load she did not predict: its direction is where it pushes her hand)."""
        return self._ref.copy()

    def _expected(self, acc) -> np.ndarray:
        return expected_load(self.mass or 0.0, acc)


__all__ = ["G", "G_VEC", "LoadExpectation", "distance_to_segment", "expected_load", "known_mass",
           "mass_from_load", "unexpected"]
