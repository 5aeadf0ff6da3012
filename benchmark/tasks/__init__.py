"""The tasks, one module each, registered by name in ``TASKS``.

Every module in this package that is not private is imported here, so adding a task is adding a
file with a ``@register_task`` class; tests pick it up automatically.
"""

from __future__ import annotations

import importlib
import pkgutil

from .base import (
    TASKS,
    Percept,
    Phase,
    Pose,
    SceneState,
    Skill,
    Status,
    Task,
    TaskParams,
    closure_to_ctrl,
    make_task,
    register_task,
)

for _info in pkgutil.iter_modules(__path__):
    if not _info.name.startswith("_") and _info.name not in ("base", "common"):
        importlib.import_module(f"{__name__}.{_info.name}")

__all__ = ["TASKS", "Percept", "Phase", "Pose", "SceneState", "Skill", "Status", "Task", "TaskParams",
           "closure_to_ctrl", "make_task", "register_task"]
