"""Ray stays optional: a clear error without it; the executor connects and disconnects as told
(checked against a stand-in for ``ray``, so these run whether Ray is installed or not)."""

from __future__ import annotations

import sys

import pytest

from benchmark.app.pipeline.ray_executor import RayExecutor


def test_a_missing_ray_names_the_extra_to_install(monkeypatch):
    from benchmark.app.pipeline.bench import make_executor

    monkeypatch.setitem(sys.modules, "ray", None)   # import ray -> ImportError
    with pytest.raises(ImportError, match=r"pip install 'kinedex-bench\[ray\]'"):
        make_executor("ray", 2)


class _FakeRay:
    """Records what the executor does with the cluster connection."""

    def __init__(self, initialized: bool):
        self.initialized, self.calls = initialized, []

    def is_initialized(self):
        return self.initialized

    def init(self, **kw):
        self.calls.append(("init", kw))
        self.initialized = True

    def shutdown(self):
        self.calls.append(("shutdown", {}))
        self.initialized = False

    def cluster_resources(self):
        return {"CPU": 3.0}

    def nodes(self):
        return [{"Alive": True, "Resources": {"CPU": 3.0}}]


@pytest.mark.parametrize("address, connected, expected", [
    (None, False, [("init", {"num_cpus": 3, "include_dashboard": False}), ("shutdown", {})]),
    ("auto", False, [("init", {"address": "auto"}), ("shutdown", {})]),   # shutdown only disconnects
    ("auto", True, []),                                                    # the caller's connection
])
def test_connects_as_asked_and_only_undoes_its_own_connection(monkeypatch, tmp_path, address, connected, expected):
    import benchmark.app.pipeline.ray_executor as rx

    fake = _FakeRay(connected)
    monkeypatch.setattr(rx, "import_ray", lambda: fake)
    ex = RayExecutor(workers=3, address=address)
    out = ex.run(str(tmp_path), [], progress=False)
    assert fake.calls == expected and out.done == {}
    assert ex.workers == 3


def test_only_the_ray_executor_module_imports_ray_and_only_when_used():
    import subprocess

    code = ("import sys, benchmark.app.pipeline, benchmark.app.pipeline.bench, benchmark.app.pipeline.ray_executor, "
            "benchmark.app.pipeline.perf, benchmark.app.cli.bench; print('ray' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip() == "False"
