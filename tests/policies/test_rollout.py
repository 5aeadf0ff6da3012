import gymnasium as gym
import numpy as np
import pytest

from policies import Policy, TemporalEnsembler, Trainer, make_config, run_policy_episode
from policies.rollout import run_policy_episodes


class FakeHandEnv(gym.Env):
    """A tiny stand-in for the benchmark env: success once the summed action exceeds a threshold."""

    def __init__(self, n_joints=12, hw=(24, 32), success_at=None, fail_at=None, truncate_at=None):
        self.n_joints, self.hw = n_joints, hw
        self.success_at, self.fail_at, self.truncate_at = success_at, fail_at, truncate_at
        self.actions = []

    def _obs(self):
        h, w = self.hw
        k = float(self.t)
        return {
            "front_rgb": np.full((h, w, 3), self.t % 255, np.uint8),
            "wrist_rgb": np.zeros((h, w, 3), np.uint8),
            "tactile": np.full((5, 120, 3), 0.1 * k, np.float32),
            "fingertip_force": np.tile(np.array([0.0, 0.0, k], np.float32), (5, 1)),
            "ee_pose": np.full(6, 0.01 * k, np.float32),
            "hand_qpos": np.zeros(self.n_joints, np.float32),
        }

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.actions = 0, []
        return self._obs(), {"status": "running", "fingertip_force": self._obs()["fingertip_force"]}

    def step(self, action):
        self.actions.append(np.asarray(action))
        self.t += 1
        status = "running"
        if self.success_at is not None and self.t >= self.success_at:
            status = "success"
        if self.fail_at is not None and self.t >= self.fail_at:
            status = "dropped_object"
        obs = self._obs()
        truncated = self.truncate_at is not None and self.t >= self.truncate_at
        return obs, float(status == "success"), status != "running", truncated, {
            "status": status, "fingertip_force": obs["fingertip_force"]}  # fmt: skip


class RampPolicy(Policy):
    """Chunk predicted at step s: rows (s + j) for j = 0..15, in every action dim."""

    def __init__(self, a=23):
        self.a, self.calls, self.seeds, self.history_lengths = a, 0, [], []

    def reset(self, seed=None):
        self.seeds.append(seed)
        self.calls = 0

    def predict(self, obs_history):
        self.history_lengths.append(len(obs_history))
        s = self.calls
        self.calls += 1
        return np.repeat((s + np.arange(16, dtype=np.float32))[:, None], self.a, axis=1)


def test_success_forces_and_history():
    env, policy = FakeHandEnv(success_at=5), RampPolicy()
    out = run_policy_episode(env, policy, "full", seed=3, max_steps=20, ensembler=TemporalEnsembler())
    assert out["success"] and out["failure_reason"] is None and out["steps"] == 5
    assert out["predicted_force"].shape == (5, 5) and out["sensed_force"].shape == (5, 5)
    assert np.allclose(out["sensed_force"][:, 0], [1, 2, 3, 4, 5])  # |(0, 0, t)| after each step
    assert np.allclose(out["predicted_force"][:, 0], [0, 1, 2, 3, 4])  # ramp chunks agree on step t
    assert out["force_control"] is True and out["variant"] == "full" and out["duration_s"] >= 0
    assert policy.seeds == [3] and set(policy.history_lengths) == {2} and policy.calls == 5
    assert out["recorded"] == {}
    rec = run_policy_episode(FakeHandEnv(success_at=5), RampPolicy(), "full", seed=3, max_steps=20,
                             record=("front_rgb", "tactile", "no_such_key"))
    assert set(rec["recorded"]) == {"front_rgb", "tactile"}            # keys the env does not give are skipped
    assert rec["recorded"]["front_rgb"].shape == (6, 24, 32, 3)        # the reset frame and one per step
    assert rec["recorded"]["front_rgb"][:, 0, 0, 0].tolist() == [0, 1, 2, 3, 4, 5]


def test_chunk_execution_without_ensembler_and_failures():
    env, policy = FakeHandEnv(fail_at=6), RampPolicy()
    out = run_policy_episode(env, policy, "no_force_control", seed=0, max_steps=20, n_action_steps=4)
    assert not out["success"] and out["failure_reason"] == "dropped_object" and out["steps"] == 6
    assert policy.calls == 2  # steps 0 and 4
    assert np.allclose(out["actions"][:, 0], [0, 1, 2, 3, 1, 2])
    assert out["force_control"] is False
    timeout = run_policy_episode(FakeHandEnv(), RampPolicy(), "full", seed=0, max_steps=4)
    assert timeout["failure_reason"] == "timeout" and timeout["steps"] == 4
    trunc = run_policy_episode(FakeHandEnv(truncate_at=2), RampPolicy(), "full", seed=0, max_steps=9)
    assert trunc["failure_reason"] == "truncated" and trunc["steps"] == 2
    with pytest.raises(KeyError):
        run_policy_episode(FakeHandEnv(), RampPolicy(), "no_such_variant", seed=0, max_steps=1)


def test_trained_diffusion_policy_in_the_loop(buffer, tmp_path):
    arrays, ends = buffer
    policy = Trainer(make_config("tiny"), arrays, ends, tmp_path, max_steps=1, progress=False).inference_policy
    runs = [
        run_policy_episode(FakeHandEnv(success_at=3), policy, "full", seed=11, max_steps=10,
                           ensembler=TemporalEnsembler())
        for _ in range(2)
    ]  # fmt: skip
    assert runs[0]["steps"] == 3 and runs[0]["actions"].shape == (3, 23)
    assert np.allclose(runs[0]["actions"], runs[1]["actions"])  # seeded: reproducible


def test_batched_trials_match_one_at_a_time(buffer, tmp_path):
    """Lockstep trials with batched inference give each trial what it gets alone (own noise,
    own end step), up to floating-point rounding of the batched network pass."""
    arrays, ends = buffer
    policy = Trainer(make_config("tiny"), arrays, ends, tmp_path, max_steps=1, progress=False).inference_policy
    ends_at, seeds = [3, 6, 4], [5, 6, 7]
    alone = [run_policy_episode(FakeHandEnv(success_at=e), policy, "full", seed=s, max_steps=10,
                                ensembler=TemporalEnsembler()) for e, s in zip(ends_at, seeds)]
    batched = run_policy_episodes([FakeHandEnv(success_at=e) for e in ends_at], policy, "full", seeds, max_steps=10,
                                  make_ensembler=TemporalEnsembler)
    assert [r["steps"] for r in batched] == ends_at and all(r["success"] for r in batched)
    assert [r["seed"] for r in batched] == seeds
    for a, b in zip(alone, batched):
        assert np.allclose(a["actions"], b["actions"], atol=1e-4)
    assert not np.allclose(batched[0]["actions"][:3], batched[1]["actions"][:3], atol=1e-3)  # own noise per seed


def test_batched_rollout_falls_back_for_policies_without_batching():
    policy = RampPolicy()
    out = run_policy_episodes([FakeHandEnv(success_at=4)], policy, "no_force_control", [1, 2], max_steps=10,
                              make_ensembler=TemporalEnsembler)
    assert [r["steps"] for r in out] == [4, 4] and policy.seeds == [1, 2]
    assert all(r["force_control"] is False for r in out)
    with pytest.raises(ValueError, match="environments"):
        run_policy_episodes([FakeHandEnv()], _Batchable(), "full", [1, 2], max_steps=1)


class _Batchable(RampPolicy):
    def reset_batch(self, seeds):
        self.seeds = list(seeds)

    def predict_batch(self, histories, rows):
        return np.stack([self.predict(h) for h in histories])
