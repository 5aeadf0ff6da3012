"""The locked environment: what `make install` puts in .venv is exactly requirements.lock, and the
lock pins everything kinedex-bench needs (directly or through another package)."""

import re

import pytest

from benchmark import provenance as P


def test_installed_packages_match_the_lock():
    assert P.lock_mismatches() == []


def test_the_lock_pins_the_packages_that_decide_the_numbers():
    pins = P.read_lock()
    for name in P.TRACKED:
        assert name in pins, f"{name} is not pinned in {P.LOCK_FILE}"
        assert P.dist_version(name) == pins[name]


def test_the_makefile_installs_from_the_lock_and_checks_it():
    mk = (P.REPO_ROOT / "Makefile").read_text()
    assert re.search(r"^LOCK\s*:=\s*requirements\.lock$", mk, re.M)
    assert '-c $(LOCK) -e ".[dev]"' in mk
    assert "--check-lock $(LOCK)" in mk
    assert "pip-compile" in mk and "CUSTOM_COMPILE_COMMAND=\"make lock\"" in mk


def test_a_version_drift_is_named(tmp_path):
    lock = tmp_path / "lock.txt"
    have = P.dist_version("numpy")
    lock.write_text("# header\nnumpy==0.0.1\n    # via x\nnot-a-real-package-kb==1.0\n")
    problems = P.lock_mismatches(lock)
    assert f"numpy {have} is installed, the lock has 0.0.1" in problems
    assert "not-a-real-package-kb==1.0 is locked but not installed" in problems
    # everything kinedex-bench needs and this lock lacks is listed too (mujoco among them)
    assert any(p.startswith("mujoco ") and "not in the lock" in p for p in problems)


def test_an_unreadable_lock_line_is_refused(tmp_path):
    lock = tmp_path / "lock.txt"
    lock.write_text("numpy>=1.0\n")
    with pytest.raises(ValueError, match="expected name==version"):
        P.read_lock(lock)
    with pytest.raises(FileNotFoundError, match="make lock"):
        P.read_lock(tmp_path / "absent.txt")


def test_version_changes_names_what_moved():
    now = P.versions()
    assert P.version_changes(now) == {}
    old = {**now, "mujoco": "4.0.0"}
    assert P.version_changes(old) == {"mujoco": ("4.0.0", now["mujoco"])}
    assert set(now) >= {*P.TRACKED, "kinedex-bench", "python"}
