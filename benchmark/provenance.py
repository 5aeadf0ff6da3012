"""Provenance: which software made an artifact, so that a number can be told from a version drift.

A simulation outcome depends on the exact solver build (mujoco 4.0.1 and 4.1.0 give a different
squeeze on the same cup-picking seed), so every artifact records :func:`provenance`: episode stores
(store attrs and every episode's metadata), checkpoints, job results and ``run_info.json``. The
packages recorded are the ones whose version can change a number (:data:`TRACKED`) plus this
package, Python and the git commit of the checkout the code runs from (``None`` outside a git
checkout, e.g. an installed wheel).

The versions come from the installed distributions' metadata (``importlib.metadata``): nothing
heavy is imported, so recording provenance costs microseconds and works in a process that never
imports torch.

The lock file (``requirements.lock``, made by ``make lock`` with pip-tools) pins every package the
benchmark installs; :func:`lock_mismatches` compares it with what is installed (the test suite and
``make install`` run it), so a run can only be made with the locked versions unless someone installs
by hand, and then the artifacts say so.
"""

from __future__ import annotations

import functools
import platform
import re
import subprocess
from importlib import metadata
from pathlib import Path

#: distributions whose version can change a simulated or learned number
TRACKED = ("mujoco", "pin", "placo", "torch", "numpy")
PACKAGE = "kinedex-bench"
REPO_ROOT = Path(__file__).resolve().parent.parent
LOCK_FILE = REPO_ROOT / "requirements.lock"


def canonical_name(name: str) -> str:
    """PEP 503 normalised distribution name (``Typing_Extensions`` -> ``typing-extensions``)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def dist_version(name: str) -> str | None:
    """Installed version of distribution ``name``, or None when it is not installed."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def package_version() -> str:
    """Installed version of kinedex-bench (``0+unknown`` when run from a tree that is not installed)."""
    return dist_version(PACKAGE) or "0+unknown"


def versions() -> dict[str, str | None]:
    """``{name: version}`` for :data:`TRACKED`, kinedex-bench and Python (None: not installed)."""
    out = {name: dist_version(name) for name in TRACKED}
    out[PACKAGE] = package_version()
    out["python"] = platform.python_version()
    return out


@functools.cache
def git_state() -> tuple[str | None, bool | None]:
    """(commit, dirty) of the git checkout this code runs from; (None, None) outside one."""
    def git(*args):
        return subprocess.run(["git", *args], capture_output=True, text=True, timeout=10, cwd=REPO_ROOT)

    try:
        head = git("rev-parse", "HEAD")
        if head.returncode != 0:
            return None, None
        top = git("rev-parse", "--show-toplevel").stdout.strip()
        if not top or Path(top).resolve() != REPO_ROOT:   # some other repository above an installed copy
            return None, None
        dirty = git("status", "--porcelain", "--untracked-files=no").stdout.strip() != ""
        return head.stdout.strip(), dirty
    except (OSError, subprocess.SubprocessError):
        return None, None


def provenance() -> dict:
    """``{"versions": {...}, "git_commit": str | None, "git_dirty": bool | None}``."""
    commit, dirty = git_state()
    return {"versions": versions(), "git_commit": commit, "git_dirty": dirty}


def version_changes(recorded: dict | None, current: dict | None = None,
                    names: tuple[str, ...] = TRACKED) -> dict[str, tuple[str | None, str | None]]:
    """``{name: (recorded, current)}`` for the packages in ``names`` whose versions differ between two
    ``versions()`` dicts (``current`` defaults to the installed versions)."""
    recorded = recorded or {}
    current = versions() if current is None else current
    return {n: (recorded.get(n), current.get(n)) for n in names if recorded.get(n) != current.get(n)}


def describe_versions(v: dict, names: tuple[str, ...] = (*TRACKED, PACKAGE, "python")) -> str:
    """One line: ``mujoco 4.0.1, pin 3.8.0, ...``."""
    return ", ".join(f"{n} {v.get(n) or 'absent'}" for n in names if n in v)


# --------------------------------------------------------------------------- the lock file
def read_lock(path: str | Path = LOCK_FILE) -> dict[str, str]:
    """``{canonical name: version}`` of a pip-compile output (``name==version`` lines)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no lock file at {path}: run `make lock` to create it")
    pins = {}
    for raw in path.read_text().splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line or line.startswith("-"):
            continue
        m = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;]+)(\s*;.*)?", line)
        if not m:
            raise ValueError(f"{path}: cannot read lock line {raw!r} (expected name==version)")
        pins[canonical_name(m.group(1))] = m.group(2)
    return pins


def _dependency_closure(root: str, extras: tuple[str, ...]) -> set[str]:
    """Canonical names of the installed distributions ``root[extras]`` depends on, transitively."""
    from packaging.requirements import Requirement

    seen: set[str] = set()
    todo = [(root, extras)]
    while todo:
        name, ex = todo.pop()
        try:
            reqs = metadata.requires(name) or []
        except metadata.PackageNotFoundError:
            continue
        for spec in reqs:
            r = Requirement(spec)
            envs = [{"extra": e} for e in ex] or [{"extra": ""}]
            if r.marker is not None and not any(r.marker.evaluate(e) for e in envs):
                continue
            dep = canonical_name(r.name)
            if dep not in seen:
                seen.add(dep)
                todo.append((dep, tuple(r.extras)))
    return seen


def lock_mismatches(path: str | Path = LOCK_FILE, extras: tuple[str, ...] = ("dev",)) -> list[str]:
    """What differs between the lock file and this environment, one sentence each (empty: in step).

    Checked both ways: every locked package is installed at its locked version, and every package
    that kinedex-bench (with ``extras``) needs, directly or through another package, is in the lock.
    """
    pins = read_lock(path)
    problems = []
    for name, want in sorted(pins.items()):
        have = dist_version(name)
        if have is None:
            problems.append(f"{name}=={want} is locked but not installed")
        elif _same_version(have, want) is False:
            problems.append(f"{name} {have} is installed, the lock has {want}")
    for name in sorted(_dependency_closure(PACKAGE, extras) - set(pins)):
        problems.append(f"{name} {dist_version(name)} is a dependency of {PACKAGE} but not in the lock")
    return problems


def _same_version(a: str, b: str) -> bool:
    from packaging.version import InvalidVersion, Version

    try:
        return Version(a) == Version(b)
    except InvalidVersion:
        return a == b


def main(argv: list[str] | None = None) -> int:
    """``python -m benchmark.provenance [--check-lock [LOCK]]``: print the versions, or check them."""
    import argparse
    import json

    ap = argparse.ArgumentParser(prog="python -m benchmark.provenance", description=main.__doc__)
    ap.add_argument("--check-lock", nargs="?", const=str(LOCK_FILE), metavar="LOCK",
                    help="exit 1 when the installed packages differ from the lock file (default requirements.lock)")
    args = ap.parse_args(argv)
    if args.check_lock:
        problems = lock_mismatches(args.check_lock)
        for p in problems:
            print(f"lock mismatch: {p}")
        if problems:
            print(f"{len(problems)} difference(s) from {args.check_lock}: reinstall with `make install` "
                  f"(or regenerate the lock with `make lock` if the change is intended)")
            return 1
        print(f"installed packages match {args.check_lock} ({len(read_lock(args.check_lock))} pins)")
        return 0
    print(json.dumps(provenance(), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
