"""The documented entry points exist: ``benchmark.make`` (lazily: ``import benchmark`` stays light)."""

import subprocess
import sys

import pytest

import benchmark


def test_benchmark_make_builds_the_env_the_docs_promise():
    env = benchmark.make("bottle_picking", hand="xhand", render=False, seed=0)
    try:
        assert isinstance(env, benchmark.KinedexEnv)
        assert env.action_space.shape == (23,)
        assert env.task.name == "bottle_picking"
    finally:
        env.close()


def test_import_benchmark_does_not_import_the_simulator():
    code = "import sys, benchmark; print('mujoco' in sys.modules, 'torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_an_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        benchmark.nope  # noqa: B018
