"""Third-party collectors are found through real entry-point metadata (a ``*.dist-info`` folder on
``sys.path``, as ``pip install`` writes it) and then work like the built-ins."""

import sys
from pathlib import Path

import pytest

from collectors import COLLECTORS, make_collection_env, make_collector

from .conftest import H, W

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "collector_plugin"


@pytest.fixture
def installed(fake_install):
    fake_install("kinedex-scripted-collector", EXAMPLE,
                 {"kinedex_bench.collectors": {"scripted": "kinedex_scripted_collector:ScriptedCollector"}})
    COLLECTORS.reload_entry_points()
    yield
    COLLECTORS.unregister("scripted")
    sys.modules.pop("kinedex_scripted_collector", None)


def test_entry_point_plugin_is_discovered_and_collects(installed, capsys):
    assert "scripted" in COLLECTORS.names()
    assert COLLECTORS.source("scripted") == "plugin:kinedex_scripted_collector:ScriptedCollector"
    from benchmark.app.cli import main

    assert main(["list", "collectors"]) == 0
    assert "scripted" in capsys.readouterr().out
    c = make_collector("scripted", noise_m=0.001, max_demo_s=0.5)
    env = make_collection_env(c, "free_object", "xhand", H, W)
    ep = c.collect(env, "free_object", 0)
    assert ep.meta["collector"] == "scripted" and ep.meta["failure_reason"] == "capped"
    assert ep.data["action"].shape == (len(ep.data["time"]), env.world.hand.action_dim)


def test_without_the_metadata_there_is_no_plugin():
    COLLECTORS.reload_entry_points()
    assert "scripted" not in COLLECTORS.names()
