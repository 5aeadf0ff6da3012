"""kinedex-bench: the simulated world, tasks, episode store, preprocessing, pipeline and CLI."""

import os as _os

# headless offscreen rendering by default; must be set before mujoco is imported
_os.environ.setdefault("MUJOCO_GL", "egl")
if _os.environ["MUJOCO_GL"] == "egl":
    _os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

__version__ = "0.1.0"


def __getattr__(name: str):
    """``benchmark.make`` (and ``benchmark.KinedexEnv``) without importing MuJoCo at ``import benchmark``."""
    if name in ("make", "KinedexEnv"):
        from . import env

        return getattr(env, name)
    raise AttributeError(f"module 'benchmark' has no attribute {name!r}")


__all__ = ["KinedexEnv", "__version__", "make"]
