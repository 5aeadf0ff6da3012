import importlib.util
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def policy_learning_tool():
    """``tools/policy_learning.py`` imported as a module (tools are scripts, not a package)."""
    spec = importlib.util.spec_from_file_location("policy_learning", ROOT / "tools" / "policy_learning.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
