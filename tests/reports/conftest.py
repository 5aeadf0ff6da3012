"""Fixtures for the report tests: one report built from synthetic stored results."""

from __future__ import annotations

import pytest

from reports.synthetic import EXPECTED, make_trials, write_run


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    from reports.build import build_report

    run = write_run(tmp_path_factory.mktemp("run"), make_trials(), EXPECTED)
    written = build_report(run)
    return run, written
