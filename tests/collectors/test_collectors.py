"""Every collector on every registered task and hand: one short attempt gives a valid episode
(all keys, one T, the dtypes, complete metadata) that the episode store accepts, and a failed
(here: capped) attempt is recorded with its reason. Adding a task needs no new test code."""

import numpy as np
import pytest

from benchmark.dataset import EpisodeStore
from benchmark.tasks import TASKS
from collectors import COLLECTORS, make_collection_env, make_collector

from .conftest import H, W

HUMAN = [c for c in ("kinesthetic", "teleop") if c in COLLECTORS]
CASES = [(c, t, h) for c in HUMAN for t in TASKS.names() for h in TASKS.get(t).hands]
KEYS = {"front_rgb": np.uint8, "wrist_rgb": np.uint8, "tactile": np.float32, "fingertip_force": np.float32,
        "ee_pose": np.float32, "hand_qpos": np.float32, "action": np.float32, "qpos": np.float64,
        "qvel": np.float64, "mocap_pos": np.float64, "mocap_quat": np.float64, "time": np.float64,
        "phase": np.int16, "operator_mask_front": np.bool_, "operator_mask_wrist": np.bool_}
META = ("task", "collector", "hand", "seed", "success", "failure_reason", "duration_s", "operator",
        "model_fingerprint", "collector_info", "version", "extra")


def test_builtins_are_registered_and_unknown_names_listed():
    assert {"kinesthetic", "oracle"} <= set(COLLECTORS.names())
    with pytest.raises(ValueError, match="valid collectors"):
        make_collector("no_such_collector")
    with pytest.raises(ValueError, match="unknown operator parameter"):
        make_collector("kinesthetic", {"operator.nope": 1})
    with pytest.raises(ValueError, match="unknown kinesthetic collector parameter"):
        make_collector("kinesthetic", None, speed=3)


def check_episode(ep, env, collector, task, seed):
    d = ep.data
    assert set(KEYS) <= set(d), set(KEYS) - set(d)
    T = d["time"].shape[0]
    assert T >= 2
    for k, dt in KEYS.items():
        assert d[k].shape[0] == T, k
        assert d[k].dtype == dt, (k, d[k].dtype)
    hand = env.world.hand
    assert d["front_rgb"].shape[1:] == (H, W, 3) and d["operator_mask_wrist"].shape[1:] == (H, W)
    assert d["tactile"].shape[1:] == (5, 120, 3) and d["fingertip_force"].shape[1:] == (5, 3)
    assert d["action"].shape[1:] == (hand.action_dim,)
    assert d["qpos"].shape[1:] == (env.world.model.nq,) and d["qvel"].shape[1:] == (env.world.model.nv,)
    assert d["mocap_pos"].shape[1:] == (env.world.model.nmocap, 3)
    assert np.all(np.diff(d["time"]) > 0) and np.all(np.isfinite(d["action"]))
    m = ep.meta
    for k in META:
        assert k in m, k
    assert m["task"] == task and m["collector"] == collector.name and m["hand"] == hand.name and m["seed"] == seed
    assert isinstance(m["success"], bool)
    if not m["success"]:
        assert isinstance(m["failure_reason"], str) and m["failure_reason"]
    assert m["operator"] == collector.operator.to_dict()
    assert len(m["model_fingerprint"]) == 64
    assert m["extra"]["image"] == {"height": H, "width": W}
    assert m["duration_s"] == pytest.approx(d["time"][-1], abs=1e-6)


@pytest.mark.parametrize("name,task,hand", CASES)
def test_short_attempt_gives_a_valid_episode(name, task, hand, tmp_path):
    collector = make_collector(name, max_demo_s=0.3)
    env = make_collection_env(collector, task, hand, H, W)
    ep = collector.record(env, task, 3)        # collect, timed
    env.close()
    check_episode(ep, env, collector, task, 3)
    assert not ep.meta["success"] and ep.meta["failure_reason"] == "capped"
    assert 0 < ep.meta["cpu_s"] < 120
    store = EpisodeStore.create(tmp_path / "s")
    store.append(ep)
    back = EpisodeStore.open(tmp_path / "s").get_episode(0)
    assert back.meta["failure_reason"] == "capped"
    assert np.array_equal(back.data["front_rgb"], ep.data["front_rgb"])


def test_oracle_collector_records_a_full_episode():
    collector = make_collector("oracle")
    env = make_collection_env(collector, "free_object", "xhand", H, W)
    ep = collector.collect(env, "free_object", 0)
    check_episode(ep, env, collector, "free_object", 0)
    assert ep.meta["success"]
    assert not ep.data["operator_mask_front"].any()
    # recorded action = commanded action: the hand part is the actuator target, not the measurement
    assert ep.data["action"].shape[1] == env.world.hand.action_dim


def test_oracle_episode_starts_at_the_reset_and_recording_does_not_change_the_run():
    """Frame 0 is the reset state, the action after frame t is command t (as the other collectors
    record), and the recorded run is the unrecorded one (the world refreshes its kinematics after
    every step, so the recorder's refresh changes nothing the controllers read)."""
    import benchmark.env as E
    from collectors.oracle import run_oracle

    collector = make_collector("oracle")
    env = make_collection_env(collector, "free_object", "xhand", H, W)
    ep = collector.collect(env, "free_object", 1)
    bare = run_oracle(E.make("free_object", hand="xhand", render=False), 1)
    assert ep.data["time"][0] == 0.0
    assert len(ep.data["time"]) == bare.steps + 1
    np.testing.assert_allclose(ep.data["action"][:-1], bare.actions, atol=1e-5)
    np.testing.assert_array_equal(ep.data["action"][-1], ep.data["action"][-2])
    reset_obs, _ = E.make("free_object", hand="xhand", render=False).reset(seed=1)
    np.testing.assert_allclose(ep.data["ee_pose"][0], reset_obs["ee_pose"], atol=1e-6)
    np.testing.assert_allclose(ep.data["object_state"][0], reset_obs["object_state"], atol=1e-6)


@pytest.mark.parametrize("contact", [0.0, 0.01])
def test_oracle_dart_noise_perturbs_what_is_sent_not_what_is_recorded(contact):
    collector = make_collector("oracle", action_noise_m=0.01, action_noise_contact_m=contact)
    env = make_collection_env(collector, "free_object", "xhand", H, W)
    sent, step = [], env.step

    def spy(action):
        sent.append(np.asarray(action, dtype=float).copy())
        return step(action)

    env.step = spy
    ep = collector.collect(env, "free_object", 0)
    recorded = ep.data["action"][:-1].astype(float)
    assert len(sent) == len(recorded) > 10
    diff = np.stack(sent) - recorded
    np.testing.assert_allclose(diff[:, 3:], 0, atol=1e-5)   # rotation, hand and forces as commanded
    # frame k + 1 is what step k led to: step j is noisy until a frame 1..j shows the fingertips touching
    force = ep.data["fingertip_force"][1:, :, 0].sum(axis=1)
    first = int(np.argmax(force > collector.CONTACT_N))
    assert force[first] > collector.CONTACT_N and 10 < first < len(sent) - 10
    noisy = diff[: first + 1, :3] if not contact else diff[:, :3]
    assert 0.008 < noisy.std() < 0.012          # the tcp position sent carries the 1 cm noise
    if not contact:                              # after the first touch the oracle's own command goes out
        np.testing.assert_allclose(diff[first + 1:, :3], 0, atol=1e-5)
    assert ep.meta["collector_info"] is not None and ep.meta["extra"]["collector_params"]["action_noise_m"] == 0.01
    with pytest.raises(ValueError, match="action_noise_m"):
        make_collector("oracle", action_nosie_m=0.01)


def test_stored_actions_lie_in_the_action_space():
    """A measured action outside the env's action space (a 144.5 N force read in the frame where
    the thumb pad struck the table) is stored clipped to the hand's bounds."""
    from collectors.recording import Recorder

    collector = make_collector("oracle")
    env = make_collection_env(collector, "free_object", "xhand", H, W)
    env.reset(seed=0)
    rec = Recorder(env)
    rec.frame(-1)
    rec.frame(-1)
    lo, hi = env.world.hand.action_bounds()
    actions = np.tile((lo + hi) / 2, (2, 1))
    actions[0, env.world.hand.force_slice] = [144.5, 1.0, 0.0, 0.0, 0.0]
    stored = rec.arrays(actions)["action"]
    assert stored[0, env.world.hand.force_slice][0] == pytest.approx(hi[env.world.hand.force_slice][0])
    assert stored[0, env.world.hand.force_slice][1] == pytest.approx(1.0)
    np.testing.assert_allclose(stored[1], actions[1], rtol=1e-6)
