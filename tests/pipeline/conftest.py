"""Loads the test stages from their file under a module name that cannot be imported by name,
so worker processes (local and Ray) must load them through the stage-source mechanism."""

import importlib.util
import sys
from pathlib import Path

NAME = "kinedex_pipeline_test_stages"

if NAME not in sys.modules:
    _spec = importlib.util.spec_from_file_location(NAME, Path(__file__).with_name("dummy_stages.py"))
    _mod = importlib.util.module_from_spec(_spec)
    sys.modules[NAME] = _mod
    _spec.loader.exec_module(_mod)
