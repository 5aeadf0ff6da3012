"""Imports run one way: the world (benchmark.sim, tasks, env, dataset, preprocess, ...) <- the actors
(collectors -> retargeting; policies) <- the application (benchmark.app: pipeline, CLI, perf), and
reports read tidy tables: they import neither actors nor the application. No module imports itself
back through others (no file-level cycle). Read from the source with ast, function-level imports
and importlib strings included, so lazy imports cannot hide an edge."""

import ast
import re
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("benchmark", "collectors", "retargeting", "policies", "reports")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for p in (ROOT / pkg).rglob("*.py"):
            parts = list(p.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = p
    return out


def _graph() -> dict[str, set[str]]:
    mods = _modules()

    def known(name):
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name

    edges = defaultdict(set)
    for mod, path in mods.items():
        src = path.read_text()
        pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(src)):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                    base = ".".join(up + ([node.module] if node.module else []))
                subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in mods]
                targets = subs + ([base] if len(subs) < len(node.names) else [])
            for t in targets:
                if (t := known(t)) and t != mod:
                    edges[mod].add(t)
        for name in re.findall(r"""import_module\(\s*["']([A-Za-z_][\w.]*)["']""", src):
            if (t := known(name)) and t != mod:
                edges[mod].add(t)
    return edges


def _layer(mod: str) -> str:
    if mod.startswith("benchmark.app") or mod == "benchmark.__main__":   # `python -m benchmark` is the CLI
        return "app"
    return "world" if mod.startswith("benchmark") else mod.split(".")[0]


ALLOWED = {   # layer -> the layers it may import
    "world": {"world"},
    "retargeting": {"world", "retargeting"},
    "policies": {"world", "policies"},
    "collectors": {"world", "retargeting", "collectors"},
    "reports": {"world", "reports"},
    "app": {"world", "retargeting", "policies", "collectors", "reports", "app"},
}


def test_imports_run_one_way_between_layers():
    bad = sorted(f"{a} -> {b}" for a, bs in _graph().items() for b in bs if _layer(b) not in ALLOWED[_layer(a)])
    assert bad == []


def test_no_module_imports_itself_back():
    edges = _graph()
    index, low, stack, on, cycles, counter = {}, {}, [], set(), [], [0]

    def visit(v):   # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in list(_modules()):
        if v not in index:
            visit(v)
    assert cycles == []


def test_the_graph_sees_lazy_imports():
    edges = _graph()
    assert "collectors.oracle" in edges["benchmark.app.pipeline.stages"] or any(
        b.startswith("collectors") for b in edges["benchmark.app.pipeline.stages"])   # imported inside functions
    assert "benchmark.app.pipeline.stages" in edges["benchmark.app.pipeline.executors"]
