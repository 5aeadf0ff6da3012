"""The simulated operator's parts, without the simulator: parameters, Fitts' law, minimum jerk,
endpoint noise, delays, perception and the two grip strategies."""

import dataclasses

import numpy as np
import pytest

from collectors.operator import (
    ClosedLoopGrip,
    DelayBuffer,
    MotorSystem,
    OpenLoopGrip,
    OperatorParams,
    ReachProfile,
    ViewModel,
    fitts_time,
    min_jerk,
)
from collectors.operator.motor import effective_width, min_jerk_velocity


def test_every_parameter_has_unit_and_source():
    for f in dataclasses.fields(OperatorParams):
        assert f.metadata.get("unit"), f.name
        assert len(f.metadata.get("source", "")) > 10, f.name


def test_overrides_convert_types_and_refuse_unknown_names():
    p = OperatorParams.from_overrides({"operator.video_delay_ms": "0", "max_retries": "2", "move_and_wait": "off"})
    assert p.video_delay_ms == 0.0 and isinstance(p.video_delay_ms, float)
    assert p.max_retries == 2 and isinstance(p.max_retries, int)
    assert p.move_and_wait is False
    assert OperatorParams().video_delay_ms == 120.0          # defaults untouched
    with pytest.raises(ValueError, match="operator.video_delay_ms") as e:
        OperatorParams.from_overrides({"operator.video_dealy_ms": "0"})
    assert "valid" in str(e.value)
    with pytest.raises(ValueError, match="needs a float"):
        OperatorParams.from_overrides({"operator.video_delay_ms": "fast"})
    with pytest.raises(ValueError, match="needs a int"):
        OperatorParams.from_overrides({"operator.max_retries": "1.5"})


def test_fitts_time_grows_with_distance_and_precision():
    assert fitts_time(0.2, 0.02) > fitts_time(0.1, 0.02) > fitts_time(0.05, 0.02)
    assert fitts_time(0.1, 0.005) > fitts_time(0.1, 0.02)
    # Shannon form, MacKenzie's constants: 1 bit costs b
    assert fitts_time(0.02, 0.02) == pytest.approx(1e-3 * (12.8 + 94.7))
    assert effective_width(0.1, fitts_time(0.1, 0.02), 12.8, 94.7) == pytest.approx(0.02)


def test_min_jerk_endpoints_and_symmetry():
    t = np.linspace(0, 1, 101)
    s = min_jerk(t)
    assert s[0] == 0 and s[-1] == pytest.approx(1.0)
    assert min_jerk_velocity(0.0) == 0 and min_jerk_velocity(1.0) == pytest.approx(0.0)
    assert np.allclose(s + s[::-1], 1.0)                    # point symmetric about the midpoint
    assert np.argmax(min_jerk_velocity(t)) == 50            # peak speed at half time
    r = ReachProfile(0.75, 0.1)
    g = np.linspace(0, 1, 1001)
    p = r(g)
    assert p[0] == 0 and p[-1] == pytest.approx(1.0) and np.all(np.diff(p) >= -1e-12)
    assert r(0.75) == pytest.approx(0.9)                    # slow final phase covers the last 10%
    v = r.velocity(g)
    assert v[-1] == pytest.approx(0.0, abs=1e-9) and v[g >= 0.75].max() < 0.4 * v.max()


def test_endpoint_noise_is_signal_dependent_and_consistent_with_fitts():
    p = OperatorParams()
    m = MotorSystem(p, np.random.default_rng(0))
    eye = np.eye(3)
    ends = np.array([m.plan(0, np.zeros(3), eye, [0.1, 0, 0], eye, 0.02, 0.1).p1 for _ in range(2000)])
    sd = ends.std(0).mean()
    assert sd == pytest.approx(p.endpoint_sd_per_width * 0.02, rel=0.15)   # W_e = 4.133 sd at the Fitts time
    # same duration, larger amplitude: more noise
    T = 0.4
    assert effective_width(0.3, T, p.fitts_a_ms, p.fitts_b_ms_per_bit) > effective_width(
        0.1, T, p.fitts_a_ms, p.fitts_b_ms_per_bit)
    # the peak speed limit lengthens long moves
    sub = m.plan(0, np.zeros(3), eye, [0.5, 0, 0], eye, 0.05, 0.1)
    assert sub.duration >= m.profile.peak_velocity * 0.5 / p.peak_hand_speed - 1e-9


def test_a_moved_inertia_lengthens_a_reach_to_what_her_strength_accelerates():
    """With a load of inertia M (kinesthetic: the robot arm), a reach lasts at least
    sqrt(peak s'' * |M d| / (effort * F_max)): its planned peak acceleration then needs no more than
    ``reach_effort`` of her strongest push; without the load (or a light one) Fitts' law sets the time."""
    p = OperatorParams()
    eye = np.eye(3)
    free = MotorSystem(p, np.random.default_rng(0))
    heavy = MotorSystem(p, np.random.default_rng(0))
    mass = 8.0    # kg, along every direction; no rotational inertia
    heavy.load_inertia = lambda d6: np.concatenate([mass * np.asarray(d6[:3]), np.zeros(3)])
    fitts = free.plan(0, np.zeros(3), eye, [0.2, 0, 0], eye, 0.02, 0.1).duration
    T = heavy.plan(0, np.zeros(3), eye, [0.2, 0, 0], eye, 0.02, 0.1).duration
    strength = p.reach_effort * p.max_hand_force_n
    assert T == pytest.approx(np.sqrt(heavy.profile.peak_acceleration * mass * 0.2 / strength))
    assert T > fitts
    sub = heavy.plan(0, np.zeros(3), eye, [0.2, 0, 0], eye, 0.02, 0.1)
    tt = np.linspace(0, T, 2001)
    acc = np.gradient([sub.velocity(t)[0] for t in tt], tt)
    assert mass * np.abs(acc).max() == pytest.approx(p.reach_effort * p.max_hand_force_n, rel=0.02)   # at the peak
    light = MotorSystem(p, np.random.default_rng(0))
    light.load_inertia = lambda d6: np.concatenate([0.1 * np.asarray(d6[:3]), np.zeros(3)])
    assert light.plan(0, np.zeros(3), eye, [0.2, 0, 0], eye, 0.02, 0.1).duration == pytest.approx(fitts)


def test_delay_buffer_returns_the_state_from_delay_ago():
    buf = DelayBuffer(0.12)
    for k in range(100):
        buf.push(0.01 * k, k)
    assert buf.get(0.5) == 38                    # pushed at 0.38 s
    assert buf.get(0.99) == 87
    assert buf.get(0.05) == 0                    # not that old yet: the oldest sample
    z = DelayBuffer(0.0)
    z.push(0.0, "a")
    z.push(0.01, "b")
    assert z.get(0.01) == "b"
    with pytest.raises(ValueError):
        z.push(0.0, "c")


def test_video_view_compresses_distances_about_the_camera():
    rng = np.random.default_rng(0)
    eye = np.array([0.0, 0.0, 0.8])
    v = ViewModel(rng, 0.0, 0.0, eye=eye, depth_scale=0.8)
    a, b = np.array([0.5, 0.0, 0.1]), np.array([0.6, 0.1, 0.1])
    seen = v.point(b) - v.point(a)
    assert np.allclose(seen, 0.8 * (b - a))                  # a reach planned from it falls short
    d = ViewModel(rng, 0.0, 0.0)
    assert np.allclose(d.point(b) - d.point(a), b - a)


class _Spring:
    """A finger pressing on a rigid object at closure c0 with stiffness k (N per unit closure)."""

    def __init__(self, c0=0.5, k=15.0):
        self.c0, self.k = c0, k

    def force(self, c):
        return np.maximum(np.asarray(c) - self.c0, 0.0) * self.k


def _closed_loop(p):
    grip = ClosedLoopGrip(p)
    obj = _Spring()
    delay = DelayBuffer(1e-3 * p.reflex_latency_ms)
    target, force = np.array([1, 1, 0, 0, 0.0]), np.array([3.0, 1.5, 0, 0, 0])
    c = np.zeros(5)
    peak = np.zeros(5)
    for k in range(300):
        t = 0.01 * k
        delay.push(t, obj.force(c))
        c = grip.step(t, 0.01, target, force, delay.get(t), np.zeros(5))
        peak = np.maximum(peak, obj.force(c))
    assert np.all(grip.settled())
    return obj.force(c), peak, force


def test_closed_loop_grip_reaches_the_felt_target_and_the_reflex_delay_costs_overshoot():
    p = OperatorParams()
    f, peak, target = _closed_loop(p)
    assert f[:2] == pytest.approx(target[:2], rel=p.force_jnd)
    assert np.all(f[2:] == 0)
    f0, peak0, _ = _closed_loop(dataclasses.replace(p, reflex_latency_ms=0.0, contact_integration_ms=0.0))
    assert f0[:2] == pytest.approx(target[:2], rel=p.force_jnd)
    assert np.all(peak[:2] > peak0[:2])          # felt late: the finger runs on into the object
    assert np.all(peak[:2] < 3.0 * target[:2])


def test_thumb_and_finger_squeezing_one_free_object_share_the_correction_and_do_not_ring():
    """An object held between the thumb and a finger is free to move: both feel one squeeze, and
    either's flexion raises it. Each side corrects half of the error; with each correcting all of it
    the loop gain doubles and, felt a reflex latency late, a stiff squeeze (120 N per unit closure
    here) rings between 0 and 6 N around its 3 N target."""
    p = OperatorParams()
    grip = ClosedLoopGrip(p, friction=1.0)
    delay = DelayBuffer(1e-3 * p.reflex_latency_ms)
    target, force = np.array([1, 1, 0, 0, 0.0]), np.array([3.0, 3.0, 0, 0, 0])
    c, squeeze = np.zeros(5), []
    for k in range(400):
        t = 0.01 * k
        sq = 120.0 * max(c[0] + c[1] - 1.0, 0.0)
        delay.push(t, np.array([sq, sq, 0, 0, 0]))
        c = grip.step(t, 0.01, target, force, delay.get(t), np.zeros(5))
        squeeze.append(sq)
    last = np.array(squeeze[-100:])                        # the last second
    assert np.all(np.abs(last - 3.0) < p.force_jnd * 3.0)
    assert np.all(grip.settled()[:2])


def test_open_loop_grip_squeezes_more_the_later_contact_is_seen():
    p = OperatorParams()

    def final_closure(video_delay):
        grip = OpenLoopGrip(p, tip_travel=np.full(5, 0.06), loop_delay=video_delay + 0.074, c_max=3.0)
        obj = _Spring(c0=0.3, k=15.0)
        seen = DelayBuffer(video_delay)
        c = np.zeros(5)
        for k in range(400):
            t = 0.01 * k
            seen.push(t, obj.force(c))
            c = grip.step(t, 0.01, np.array([2, 2, 0, 0, 0.0]), np.array([3.0, 1.5, 0, 0, 0]), seen.get(t))
        assert np.all(grip.settled())
        return c

    fast, slow = final_closure(0.0), final_closure(0.25)
    assert np.all(fast[:2] > 0.3)                          # squeezed past the contact
    assert np.all(fast[:2] < 2.0)                          # ... but stopped before the planned closure
    assert np.all(slow[:2] > fast[:2] + 0.1)               # kept closing while the video lagged
    # the deliberate over-squeeze follows the open-loop grip factor
    g = OpenLoopGrip(p, tip_travel=np.full(5, 0.06), loop_delay=0.2)
    more = OpenLoopGrip(dataclasses.replace(p, open_loop_grip_factor=4.6), tip_travel=np.full(5, 0.06),
                        loop_delay=0.2)
    assert more.overgrip_closure([3.0] * 5)[0] == pytest.approx(2 * g.overgrip_closure([3.0] * 5)[0])


def test_closed_loop_grip_answers_a_fading_touch_at_the_force_loop_rate_not_the_search_speed():
    """Once in contact, a felt force that drops below the touch threshold for a moment (the
    object shifts) is too little force: the finger flexes at the loop's rate, (F* - F) / (K tau),
    not at the free search speed that would run it into a fragile object."""
    p = OperatorParams()
    grip = ClosedLoopGrip(p)
    target, force = np.array([1, 1, 0, 0, 0.0]), np.array([0.5, 0.5, 0, 0, 0])
    grip.reset(np.array([0.5, 0.5, 0, 0, 0]))
    on = np.array([0.5, 0.5, 0, 0, 0.0])
    for k in range(20):                                      # in contact, at the target
        grip.step(0.01 * k, 0.01, target, force, on, np.zeros(5))
    c0 = grip.c.copy()
    faded = np.array([0.1, 0.1, 0, 0, 0.0])                  # below touch_force_n
    for k in range(20, 30):
        grip.step(0.01 * k, 0.01, target, force, faded, np.zeros(5))
    rate = (grip.c[:2] - c0[:2]) / 0.1
    loop_rate = (0.5 - 0.1) / (p.grip_stiffness_prior_n * 1e-3 * p.grip_force_time_constant_ms)
    assert np.all(rate <= 1.05 * loop_rate)
    assert np.all(rate < 0.5 * 0.1 / (1e-3 * p.finger_approach_tau_ms))     # the search speed
    # a new grip (phase without a grip force in between) searches again
    grip.step(0.31, 0.01, target, np.zeros(5), np.zeros(5), np.zeros(5))
    c1 = grip.c.copy()
    for k in range(32, 42):
        grip.step(0.01 * k, 0.01, np.array([2, 2, 0, 0, 0.0]), force, np.zeros(5), np.zeros(5))
    assert np.all((grip.c[:2] - c1[:2]) / 0.1 > 2 * loop_rate)


def _pinch(grip, obj, shear_of, steps, t0=0.0, force=(3.0, 1.5, 0, 0, 0)):
    """Run ``grip`` against ``obj`` (a :class:`_Spring`) with the felt shear ``shear_of(c, normal)``."""
    p = grip.p
    delay = DelayBuffer(1e-3 * p.reflex_latency_ms)
    target, force = np.array([1, 1, 0, 0, 0.0]), np.asarray(force, dtype=float)
    c = grip.c.copy()
    for k in range(steps):
        t = t0 + 0.01 * k
        n = obj.force(c)
        delay.push(t, np.concatenate([n, shear_of(c, n)]))
        felt = delay.get(t)
        c = grip.step(t, 0.01, target, force, felt[:5], felt[5:])
    return c


def test_closed_loop_grip_raises_the_force_when_the_pads_near_slip():
    """Westling & Johansson: the grip is kept ``grip_safety_margin`` above the slip force of the
    load, and stays raised until the grip ends. A pad whose shear reaches friction x normal is about
    to slip, whatever the shear's origin (a shear already there when the grip was established
    counts too)."""
    p = OperatorParams()
    grip = ClosedLoopGrip(p, friction=1.0)
    obj = _Spring()
    _pinch(grip, obj, lambda c, n: 0.3 * n, 300)                      # settled, shear well inside the cone
    assert grip.force_target[:2] == pytest.approx([3.0, 1.5])
    c = _pinch(grip, obj, lambda c, n: np.minimum(0.95 * n, [3.0, 1.5, 0, 0, 0]), 300, t0=3.0)
    # the shear reached the slip force of the planned grip: the grip rose to margin x shear / mu
    assert np.all(grip.force_target[:2] >= p.grip_safety_margin * np.array([3.0, 1.5]) * 0.99)
    assert np.all(obj.force(c)[:2] >= (1 - p.force_jnd) * grip.force_target[:2])
    raised = grip.force_target.copy()
    _pinch(grip, obj, lambda c, n: 0.3 * n, 100, t0=6.0)                  # the load eases: the grip stays up
    assert np.all(grip.force_target[:2] >= raised[:2] - 1e-9)
    grip.step(7.0, 0.01, np.zeros(5), np.zeros(5), np.zeros(5), np.zeros(5))   # released
    _pinch(grip, obj, lambda c, n: 0.3 * n, 300, t0=7.01)                 # a new grip starts from the plan
    assert grip.force_target[:2] == pytest.approx([3.0, 1.5])
    # a load on one digit raises the whole grasp by one factor (raising the thumb alone would push
    # the object off the finger): total shear 4 N on 4.5 N of planned grip -> x 1.25 * 4 / 4.5
    one = ClosedLoopGrip(p, friction=1.0)
    _pinch(one, _Spring(), lambda c, n: np.array([4.0 if n[0] > 0.5 else 0.0, 0, 0, 0, 0]), 300)
    assert one.force_target[:2] == pytest.approx(np.array([3.0, 1.5]) * p.grip_safety_margin * 4.0 / 4.5)


def test_closed_loop_grip_stops_flexing_a_finger_that_slides_instead_of_pressing():
    """A finger flexed past its planned closure whose felt force no longer grows as it flexes on
    while its pad slides (a thumb curling under a cap's rim) stops flexing after about
    ``flex_stall_window``; one pressing a stiff object, or a soft one without sliding, does not."""
    p = OperatorParams()

    class Sliding(_Spring):
        def force(self, c):        # contact at 0.5, then the force saturates at 1 N whatever the flexion
            return np.minimum(super().force(c), 1.0)

    def slide(c, n):
        return np.asarray(n, dtype=float)             # shear = friction x normal: the pad slides

    grip = ClosedLoopGrip(p, friction=1.0)
    c = _pinch(grip, Sliding(), slide, 500)
    assert np.all(grip.stalled[:2]) and np.all(grip.settled()[:2])
    assert np.all(c[:2] > 1.0)                                      # flexed on past the plan first
    assert np.all(c[:2] < 1.0 + 3 * p.flex_stall_window + 0.05)     # ... then stopped
    free = ClosedLoopGrip(dataclasses.replace(p, flex_stall_gain_n=0.0), friction=1.0)   # no stall test
    c_free = _pinch(free, Sliding(), slide, 1000)   # (thumb and finger share the correction: half speed)
    assert np.all(c_free[:2] > c[:2] + 0.5)
    soft = ClosedLoopGrip(p, friction=1.0)                          # same forces, no slide: flexes on
    c_soft = _pinch(soft, Sliding(), lambda c, n: np.zeros(5), 1000)
    assert not np.any(soft.stalled) and np.all(c_soft[:2] > c[:2] + 0.5)
    stiff = ClosedLoopGrip(p, friction=1.0)
    _pinch(stiff, _Spring(), slide, 300)                            # force grows with flexion: never stalls
    assert not np.any(stiff.stalled)


def test_direct_view_errors_shrink_near_the_hand_and_the_hand_entry_is_seen_without_error():
    rng = np.random.default_rng(0)
    from benchmark.tasks import Pose, SceneState
    v = ViewModel(rng, 0.002, np.radians(2.0), relative_range=0.1)
    q = np.array([1.0, 0, 0, 0])
    scene = SceneState({"far": Pose(np.array([0.5, 0.2, 0.0]), q), "near": Pose(np.array([0.5, 0.0, 0.01]), q),
                        "hand": Pose(np.array([0.5, 0.0, 0.0]), q)})
    seen = v.scene(scene, hand=np.array([0.5, 0.0, 0.0]))
    far = np.linalg.norm(seen.objects["far"].pos - scene.objects["far"].pos)
    near = np.linalg.norm(seen.objects["near"].pos - scene.objects["near"].pos)
    assert far == pytest.approx(np.linalg.norm(v._bias["far"][0]))              # 0.2 m away: the full error
    assert near == pytest.approx(0.1 * np.linalg.norm(v._bias["near"][0]))       # 1 cm away: a tenth of it
    assert np.allclose(seen.objects["hand"].pos, scene.objects["hand"].pos)
    # without a hand position (or range 0) every object keeps its full error
    full = v.scene(scene)
    assert np.allclose(full.objects["near"].pos - scene.objects["near"].pos, v._bias["near"][0])


def test_direct_view_judges_a_slot_against_the_held_plug_next_to_it():
    """Adjacent things are judged against each other: a slot 2 cm below a plug held 4 cm from the
    hand is seen with a fifth of its own error relative to the plug, the rest of its seen error
    being the plug's; judged against the hand alone it would keep 60 % of its own error."""
    from benchmark.tasks import Pose, SceneState
    q = np.array([1.0, 0, 0, 0])
    hand = np.array([0.5, 0.0, 0.1])
    scene = SceneState({"plug": Pose(hand - [0, 0, 0.04], q), "slot": Pose(hand - [0, 0, 0.06], q),
                        "hand": Pose(hand, q)})
    rel = []
    for seed in range(200):
        v = ViewModel(np.random.default_rng(seed), 0.002, np.radians(2.0), relative_range=0.1)
        seen = v.scene(scene, hand=hand)
        err = {k: seen.objects[k].pos - scene.objects[k].pos for k in ("plug", "slot")}
        assert np.allclose(err["plug"], 0.4 * v._bias["plug"][0])
        assert np.allclose(err["slot"] - err["plug"], 0.2 * (v._bias["slot"][0] - err["plug"]))
        rel.append(np.linalg.norm(err["slot"] - err["plug"]))
    # relative error: sd ~ 0.2 * sqrt(2^2 + 0.8^2) mm per axis, far below the 0.6 x 2 mm against the hand
    assert np.median(rel) < 0.5 * np.sqrt(3) * 0.6 * 0.002


def test_closed_loop_grip_does_not_ease_off_while_pushing_the_held_part():
    """A felt force above the target eases the finger off, except while the held part is pushed
    against a resistance: then the excess is the push coming through the part, and opening the
    thumb would let the part turn out of the hand."""
    p = OperatorParams()
    target, force = np.array([1, 1, 0, 0, 0.0]), np.array([3.0, 1.5, 0, 0, 0])
    closures = {}
    for pushing in (False, True):
        grip = ClosedLoopGrip(p, friction=1.0)
        obj = _Spring()
        _pinch(grip, obj, lambda c, n: 0.3 * n, 300)                 # settled on the planned grip
        c_held = grip.c.copy()
        for k in range(100):                                         # the push adds 6 N at every pad
            n = obj.force(grip.c) + np.array([6.0, 6.0, 0, 0, 0])
            grip.step(3.0 + 0.01 * k, 0.01, target, force, n, 0.3 * n, pushing=pushing)
        closures[pushing] = grip.c[:2] - c_held[:2]
    assert np.all(closures[False] < -0.1)        # eased off: the felt force was above the target
    assert np.all(closures[True] >= -1e-9)       # held its flexion


def test_closing_on_the_object_and_letting_go_of_it_expect_contact():
    """The guarded closing steps (meta touch) and the opening of the hand off the object it held
    expect contact: the kinesthetic operator does not stop on touching what she grasps."""
    from benchmark.tasks import Phase, Skill
    from collectors.operator.human import HumanOperator

    z, eye = np.zeros(3), np.eye(3)
    h = object.__new__(HumanOperator)
    h.skill = Skill([Phase("close_1", z, eye, closure=np.full(5, 0.5), meta={"touch": True}),
                     Phase("descend", z, eye), Phase("release", z, eye)])
    h.held, h.letting_go, h.index = False, False, 0
    assert h.expects_contact
    h.index = 1
    assert not h.expects_contact
    h.index, h.letting_go = 2, True
    assert h.expects_contact


def test_feeling_for_an_opening_presses_lightly_whatever_the_target():
    """In a search phase the hand goes at most search_press_mm below the robot hand (a peg on the
    board pressed lightly); elsewhere, and upwards, the goal is the goal."""
    from benchmark.tasks import Phase
    from collectors.operator.human import HumanOperator

    h = object.__new__(HumanOperator)
    h.p = OperatorParams()
    z, eye = np.zeros(3), np.eye(3)
    tcp, deep, up = np.array([0.6, 0.0, 0.12]), np.array([0.601, 0.0, 0.10]), np.array([0.6, 0.0, 0.13])
    search, other = Phase("seat0", z, eye, meta={"search": True}), Phase("insert0", z, eye)
    assert h._light_press(search, deep, tcp) == pytest.approx([0.601, 0.0, 0.12 - 1e-3 * h.p.search_press_mm])
    assert h._light_press(other, deep, tcp) == pytest.approx(deep)
    assert h._light_press(search, up, tcp) == pytest.approx(up)


def test_a_retry_leaves_her_hand_where_it_is():
    """Starting over mid-move (a held object lost), the operator's hand stays where it is while she
    looks again: not back where it last stopped (which would yank the robot hand across the
    table, through the coupling or the retargeted arm)."""
    from types import SimpleNamespace

    from collectors.operator.human import HumanOperator, HumanState
    from collectors.operator.motor import ReachProfile, Submovement

    h = object.__new__(HumanOperator)
    h.p = OperatorParams()
    h.state = HumanState()
    h.senses = SimpleNamespace(view=SimpleNamespace(new_look=lambda: None))
    h.h_pos, h.h_rot = np.array([0.45, -0.05, 0.08]), np.eye(3)         # where she last stopped
    h.sub = Submovement(1.0, 1.0, np.array([0.45, -0.05, 0.20]), np.array([0.63, -0.01, 0.20]), np.eye(3),
                        np.eye(3), ReachProfile())
    mid, _ = h.hand_pose(1.4)
    h.retry(1.4, "slipped")
    assert h.sub is None and h.state.retries == 1
    for t in (1.45, 1.6, 2.5):
        assert h.hand_pose(t)[0] == pytest.approx(mid)
    assert np.linalg.norm(mid - [0.45, -0.05, 0.08]) > 0.1


def test_a_stop_takes_back_only_her_push_into_what_the_hand_met():
    """Stopping on an unexpected contact, her hand comes back to the robot hand along the direction
    she pushed into it and stays where it is across it (she still holds the arm as she did);
    without a direction the hand goes where the robot hand is; a hand behind the robot hand along
    the push is not pulled forward; the stop is counted and ends the move."""
    from types import SimpleNamespace

    from collectors.operator.human import HumanOperator, HumanState

    def operator(hand):
        h = object.__new__(HumanOperator)
        h.p, h.state, h.sub, h._stop_until = OperatorParams(), HumanState(), None, -1.0
        h.senses = SimpleNamespace(loop_delay=0.0)
        h.h_pos, h.h_rot = np.array(hand, dtype=float), np.eye(3)
        return h

    robot = np.array([0.50, 0.00, 0.100])
    hand = [0.503, 0.00, 0.104]            # 3 mm ahead along +x (into the obstacle), 4 mm above
    h = operator(hand)
    h.stop(1.0, robot, np.eye(3), against=[1.0, 0.0, 0.0])
    assert h.hand_pose(1.2)[0] == pytest.approx([0.50, 0.00, 0.104])
    assert h.state.stops == 1 and h.sub is None and h.next_look > 1.0
    h = operator(hand)
    h.stop(1.0, robot, np.eye(3))
    assert h.hand_pose(1.2)[0] == pytest.approx(robot)
    h = operator(hand)
    h.stop(1.0, robot, np.eye(3), against=[-2.0, 0.0, 0.0])      # she was behind it: nothing to take back
    assert h.hand_pose(1.2)[0] == pytest.approx(hand)


def test_pushing_a_part_in_she_leads_the_blocked_hand_by_her_press_force():
    """Her corrections lead a blocked coupled hand by at most max_push_past_mm, except where she
    pushes a held part in (meta press, not a search): there by press_force_n over her hand's
    stiffness."""
    from benchmark.tasks import Phase
    from collectors.operator.human import HumanOperator

    h = object.__new__(HumanOperator)
    h.p = OperatorParams()
    z, eye = np.zeros(3), np.eye(3)
    free, press = Phase("carry", z, eye), Phase("insert", z, eye, meta={"press": True})
    search = Phase("seat", z, eye, meta={"press": True, "search": True})
    assert h._push_limit(free) == pytest.approx(1e-3 * h.p.max_push_past_mm)
    assert h._push_limit(search) == pytest.approx(1e-3 * h.p.max_push_past_mm)
    assert h._push_limit(press) == pytest.approx(h.p.press_force_n / h.p.arm_stiffness_n_per_m)
    assert h._push_limit(press) * h.p.arm_stiffness_n_per_m > 1.5 * 10.0      # more than a charger's 10 N


def test_both_grips_know_where_a_squeezing_finger_touched_the_part():
    """``touch_closure``: what a ``meta["relax"]`` phase eases a squeezing finger back to (it stays
    on the part without pushing it); NaN for a finger that squeezes nothing."""
    p = OperatorParams()
    obj = _Spring(c0=0.5, k=15.0)
    target, force = np.array([1, 1, 0, 0, 0.0]), np.array([3.0, 1.5, 0, 0, 0])
    closed, open_ = ClosedLoopGrip(p), OpenLoopGrip(p, tip_travel=np.full(5, 0.06), loop_delay=0.2, c_max=3.0)
    felt, seen = DelayBuffer(1e-3 * p.reflex_latency_ms), DelayBuffer(0.1)
    c1 = c2 = np.zeros(5)
    for k in range(400):
        t = 0.01 * k
        felt.push(t, obj.force(c1))
        seen.push(t, obj.force(c2))
        c1 = closed.step(t, 0.01, target, force, felt.get(t), np.zeros(5))
        c2 = open_.step(t, 0.01, target, force, seen.get(t))
    for grip, c in ((closed, c1), (open_, c2)):
        touch = grip.touch_closure()
        assert np.all(touch[:2] >= 0.5 - 0.03)             # at (or, seen late, past) the contact
        assert np.all(touch[:2] < c[:2] - 0.05)            # ... short of the squeezed closure
        assert np.all(np.isnan(touch[2:]))
