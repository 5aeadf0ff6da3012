"""Kinesthetic teaching mechanics: the backdrivable arm follows the operator's hand through the
spring, the straps move the passive fingers, and the operator's body is in both cameras."""

import numpy as np
import pytest

from benchmark.sim.geometry import mat_to_rotvec, rotvec_to_mat
from collectors import COLLECTORS, make_collection_env, make_collector
from collectors.kinesthetic import KinestheticCoupling
from collectors.operator import ReachProfile, Submovement
from collectors.operator.body import operator_geom_ids
from collectors.operator.human import HumanCommand
from collectors.recording import Recorder

from .conftest import H, W


class ScriptedHand:
    """A stand-in for the operator: a fixed list of submovements and finger closures."""

    expects_contact = True          # a script never stops on a contact

    def __init__(self, moves, closure=lambda t: np.zeros(5)):
        self.moves, self.closure = moves, closure

    def tick(self, t, dt):
        sub = [m for m in self.moves if m.t0 <= t] or self.moves[:1]
        s = sub[-1]
        p, R = s.pose(t)
        return HumanCommand(p, R, s.velocity(t), s.acceleration(t), self.closure(t), 0, s.angular_velocity(t),
                            s.angular_acceleration(t))


class NoSenses:
    def push(self, snap):
        pass


def _coupled(hand, script, internal_model=1.0):
    c = make_collector("kinesthetic", {"arm_internal_model": internal_model})
    env = make_collection_env(c, "free_object", hand, H, W)
    env.reset(seed=0)
    w = env.world
    cp = KinestheticCoupling(w, c.operator, script(w), NoSenses())
    w.set_arm_enabled(False)
    w.set_hand_enabled(False)
    w.control_hooks.append(cp)
    return env, w, cp


@pytest.mark.parametrize("hand", ["inspire", "xhand"])
def test_arm_follows_the_operator_hand_through_the_spring(hand):
    def script(w):
        p0, r0 = w.arm.ee_pose(w.data)
        r1 = rotvec_to_mat([0, 0, 0.3]) @ r0
        return ScriptedHand([Submovement(0.2, 0.6, p0, p0 + np.array([0.08, 0.05, -0.25]), r0, r1, ReachProfile())])

    env, w, cp = _coupled(hand, script)
    lag, rot = [], []
    for _ in range(15):
        w.advance()
        p, R = w.arm.ee_pose(w.data)
        lag.append(np.linalg.norm(cp.cmd.pos - p))
        rot.append(np.linalg.norm(mat_to_rotvec(cp.cmd.rot @ R.T)))
    assert w.arm_enabled is False and np.all(w.model.actuator_gainprm[w.arm.act, 0] == 0)
    assert max(lag) < 0.02 and lag[-1] < 0.006            # bounded lag while moving, settles on the hand
    assert max(rot) < np.radians(5) and rot[-1] < np.radians(1.5)
    assert np.linalg.norm(p - cp.cmd.pos) < 0.006


def test_without_the_internal_model_the_heavy_arm_lags_more():
    def script(w):
        p0, r0 = w.arm.ee_pose(w.data)
        return ScriptedHand([Submovement(0.2, 0.5, p0, p0 + np.array([0.1, 0.0, -0.2]), r0, r0, ReachProfile())])

    lags = []
    for im in (1.0, 0.0):
        env, w, cp = _coupled("inspire", script, im)
        m = 0.0
        for _ in range(8):
            w.advance()
            m = max(m, np.linalg.norm(cp.cmd.pos - w.arm.ee_pose(w.data)[0]))
        lags.append(m)
    assert lags[1] > 2 * lags[0]


@pytest.mark.parametrize("hand", ["inspire", "xhand"])
def test_straps_move_the_passive_fingers(hand):
    def script(w):
        p0, r0 = w.arm.ee_pose(w.data)
        return ScriptedHand([Submovement(0.0, 0.1, p0, p0, r0, r0, ReachProfile())],
                            closure=lambda t: np.array([0.8, 0.8, 0.8, 0.8, 0.8]) * min(t / 0.5, 1.0))

    env, w, cp = _coupled(hand, script)
    q0 = w.hand_ctrl_measured()
    for _ in range(10):
        w.advance()
    q1 = w.hand_ctrl_measured()
    hs = w.hand
    lo, hi = np.array(hs.open_ctrl), np.array(hs.close_ctrl)
    moving = np.abs(hi - lo) > 1e-3
    closure = (q1 - lo)[moving] / (hi - lo)[moving]
    assert np.all(w.model.actuator_gainprm[w.handctl.act, 0] == 0)      # the actuators are passive
    assert np.all(closure > 0.6) and np.all(closure < 1.0)
    assert np.linalg.norm(q1 - q0) > 0.3


def _masks(name, hand="inspire", steps=3):
    c = make_collector(name)
    env = make_collection_env(c, "free_object", hand, H, W)
    env.reset(seed=0)
    bodies = c.scene_hooks(hand)[0] if name == "kinesthetic" else None
    rec = Recorder(env, bodies)
    rec.start()
    for _ in range(steps):
        rec.frame(0)
        env.world.advance()
    return env, rec


@pytest.mark.parametrize("hand", ["inspire", "xhand"])
def test_operator_bodies_appear_in_both_cameras(hand):
    env, rec = _masks("kinesthetic", hand)
    ids = operator_geom_ids(env.world.model)
    assert len(ids) >= 10
    m = env.world.model
    assert np.all(m.geom_contype[ids] == 0) and np.all(m.geom_conaffinity[ids] == 0) and np.all(m.geom_group[ids] == 5)
    for cam in ("front", "wrist"):
        frac = np.mean(rec.frames[f"operator_mask_{cam}"])
        assert 0.002 < frac < 0.5, (cam, frac)
    skin = np.array([0.87, 0.68, 0.55]) * 255
    img, mask = rec.frames["wrist_rgb"][-1], rec.frames["operator_mask_wrist"][-1]
    assert np.abs(img[mask].mean(0) - skin).max() < 60      # the masked pixels look like skin


@pytest.mark.parametrize("name", [c for c in ("teleop", "oracle") if c in COLLECTORS])
def test_no_operator_bodies_without_kinesthetic(name):
    env, rec = _masks(name)
    assert len(operator_geom_ids(env.world.model)) == 0
    assert not np.any(rec.frames["operator_mask_front"]) and not np.any(rec.frames["operator_mask_wrist"])


def test_a_held_object_meeting_something_is_felt_as_a_load_change_and_stops_the_push():
    """The load the hand carries departs by more than collision_detect_n from the one she
    predicts (the held mass's weight): the operator stops (once per change: the new load is then
    expected); phases marked meta press or thread and moments with nothing held are exempt. The
    same FeltLoad serves the kinesthetic teacher and the VR operator with a haptic glove."""
    from types import SimpleNamespace

    from benchmark.tasks import Phase
    from collectors.felt_load import FeltLoad
    from collectors.operator import OperatorParams
    from collectors.operator.load import LoadExpectation
    from collectors.operator.perception import DelayBuffer

    p = OperatorParams(contact_integration_ms=0.0)
    c = object.__new__(FeltLoad)
    c.p, c.stops = p, 0
    c.felt, c.acc = DelayBuffer(0.0), DelayBuffer(0.0)
    c.command(0.0, np.zeros(3))
    c.model = LoadExpectation(p.collision_detect_n, 0.6 / 9.81)
    carry = Phase("carry", np.zeros(3), np.eye(3))
    h = SimpleNamespace(phase=carry, held=True, skill=object(), index=3)
    weight = np.array([0.0, 0.0, -0.6])                     # the held part's weight, on the hand
    c.felt.push(0.0, weight)
    assert not c.unexpected(0.0, h)                         # the phase's reference
    c.felt.push(0.01, weight + [0.0, 0.0, 0.5])
    assert not c.unexpected(0.01, h)                        # below the threshold
    c.felt.push(0.02, weight + [0.0, 0.0, 1.5])             # the part lands on something
    assert c.unexpected(0.02, h) and c.stops == 1
    c.felt.push(0.03, weight + [0.0, 0.0, 1.6])
    assert not c.unexpected(0.03, h)                        # felt once, now expected
    for meta in ({"press": True}, {"thread": True}):
        h.phase = Phase("insert", np.zeros(3), np.eye(3), meta=meta)
        c.felt.push(0.04, weight + [0.0, 0.0, 9.0])
        assert not c.unexpected(0.04, h)
    h.phase, h.held = carry, False
    assert not c.unexpected(0.04, h) and c.stops == 1


def test_the_felt_contact_gives_the_direction_the_obstacle_pushes_the_hand():
    """Pressed down onto the table, the robot hand feels a contact whose net force points up (the
    direction a stop takes her push back along)."""
    from benchmark.sim.scene import TABLE_TOP

    def script(w):
        p0, r0 = w.arm.ee_pose(w.data)
        p1 = np.array([p0[0], p0[1], TABLE_TOP - 0.03])
        return ScriptedHand([Submovement(0.0, 0.8, p0, p1, r0, r0, ReachProfile())])

    env, w, cp = _coupled("inspire", script)
    assert cp.hand_contact(w.model, w.data)[0] == 0.0
    felt = []
    for _ in range(12):
        w.advance()
        felt.append(cp.hand_contact(w.model, w.data))
    total, net = max(felt, key=lambda f: f[0])
    assert total > 1.0
    assert net[2] > 0.5 * total
