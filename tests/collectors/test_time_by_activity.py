"""Where the operator's time goes (collectors.operator.timing): every tick is charged to one
activity, the activities sum to the episode's duration, a felt load change shows as time stopped,
and a video delay as time waiting."""

import pytest

from collectors import COLLECTORS, make_collection_env, make_collector
from collectors.operator.timing import ACTIVITIES, PHASE_ACTIVITIES, TimeLedger, classify, time_by_activity

from .conftest import H, W

TICK = 0.01


def _attempt(name, task, seed, cap, overrides=None):
    c = make_collector(name, overrides or {}, max_demo_s=cap)
    env = make_collection_env(c, task, "inspire", H, W)
    ep = c.collect(env, task, seed)
    env.close()
    return ep.meta


@pytest.mark.parametrize("name", [c for c in ("kinesthetic", "teleop") if c in COLLECTORS])
def test_activities_sum_to_the_duration_overall_and_per_phase(name):
    m = _attempt(name, "bottle_picking", 0, 3.0)
    info = m["collector_info"]
    t = info["time_by_activity"]
    assert tuple(t) == ACTIVITIES and all(v >= 0 for v in t.values())
    assert sum(t.values()) == pytest.approx(m["duration_s"], abs=TICK)
    # only the teleoperator's first tick and her clock running behind the robot's are not covered
    assert t["other"] <= (3.5 if name == "teleop" else 0.5) * TICK
    assert t["moving"] > 0 and t["waiting"] > 0
    phases = info["phase_time"]
    assert [p["name"] for p in phases] == [p[0] for p in info["phase_log"]]
    for p in phases:
        assert tuple(p["time_by_activity"]) == PHASE_ACTIVITIES
        assert sum(p["time_by_activity"].values()) == pytest.approx(p["duration_s"], abs=1e-5)
        assert p["timed_out"] == (p["outcome"] == "timeout")
    assert sum(p["duration_s"] for p in phases) <= m["duration_s"] + 1e-6


def test_a_phase_that_times_out_is_charged_to_timeout():
    led = TimeLedger()
    for k in range(10):
        led.charge(k * TICK, TICK, "moving" if k < 4 else "waiting", 0 if k < 6 else 1)
    t = time_by_activity(led, ["timeout", "done"], 0.12)
    assert t["timeout"] == pytest.approx(0.06) and t["moving"] == 0 and t["waiting"] == pytest.approx(0.04)
    assert t["other"] == pytest.approx(0.02)            # past the last tick
    assert sum(t.values()) == pytest.approx(0.12)


def test_classify_puts_the_arm_first_then_stops_fingers_holding():
    assert classify(1.0, 1.2, "primary", 1.1, True, "grasping", True, False) == "moving"
    assert classify(1.0, 1.2, "corrective", 0.0, True, "", False, False) == "correcting"
    assert classify(1.0, 0.9, "primary", 1.1, True, "grasping", False, False) == "stopped"
    assert classify(1.0, None, "", 0.0, True, "grasping", True, False) == "grasping"
    assert classify(1.0, None, "", 0.0, True, "waiting", False, False) == "waiting"
    assert classify(1.0, None, "", 0.0, True, "", True, False) == "holding"
    assert classify(1.0, None, "", 0.0, False, "", False, False) == "waiting"
    assert classify(1.0, 1.2, "primary", 0.0, True, "", False, True) == "other"


@pytest.mark.skipif("kinesthetic" not in COLLECTORS, reason="kinesthetic collector unavailable")
def test_kinesthetic_load_stops_show_as_time_stopped():
    # toothpaste_squeezing seed 9: lifting the tube, she feels a load beyond the one she predicts from
    # its weight and her planned acceleration; the grasp held it, so only that unexpected load can stop
    # her there. (The peg's scrape on the hole's rim, this test's case before, is now expected: the
    # insert is a press.)
    m = _attempt("kinesthetic", "toothpaste_squeezing", 9, 9.0)
    info = m["collector_info"]
    lift = [p for p in info["phase_time"] if p["name"] == "lift"]
    assert info["load_stops"] > 0 and lift
    load, contact = info["stops_by_phase"]["lift"]
    assert load > 0 and contact == 0
    assert lift[0]["time_by_activity"]["stopped"] > 0
    assert info["time_by_activity"]["stopped"] >= lift[0]["time_by_activity"]["stopped"]


@pytest.mark.skipif("teleop" not in COLLECTORS, reason="teleop collector unavailable")
def test_a_video_delay_shows_as_time_waiting():
    def approach_waiting(delay_ms, seed):
        # 5 s: the stack's wrist filter settles slowly after each move (the approach takes 2.9-3.7 s)
        m = _attempt("teleop", "free_object", seed, 5.0, {"operator.video_delay_ms": delay_ms,
                                                          "operator.tracking_offset_mm": 0,
                                                          "operator.tracking_jitter_mm": 0,
                                                          "operator.tracking_angle_error_deg": 0})
        first = m["collector_info"]["phase_time"][0]
        assert first["name"] == "approach" and first["outcome"] == "done"
        return first["time_by_activity"]["waiting"]

    for seed in (0, 1):        # the same moves, each followed by a wait one loop delay longer
        # at least one move's extra loop delay: 120 ms more video delay (+ the same 74 ms command path)
        assert approach_waiting(120.0, seed) > approach_waiting(0.0, seed) + 0.1


def test_the_oracle_has_no_operator_time():
    m = _attempt("oracle", "free_object", 0, 0.3)
    assert "time_by_activity" not in m["collector_info"] and "phase_time" not in m["collector_info"]
