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


def _register_gym_ids_when_gymnasium_loads() -> None:
    """``gymnasium.make("kinedex/<task>-<hand>-v0")`` works after ``import benchmark``, lazily: the
    ids are registered when gymnasium is imported (at once if it already is), so ``import benchmark``
    alone imports neither gymnasium nor MuJoCo. ``benchmark.env`` registers them itself when it loads."""
    import importlib.abc
    import importlib.util
    import sys

    def register():
        if "benchmark.env" not in sys.modules:    # benchmark.env registers at the end of its own import
            from .env import register_gym_ids

            register_gym_ids()

    if "gymnasium" in sys.modules:
        register()
        return

    class AfterGymnasium(importlib.abc.MetaPathFinder):
        def find_spec(self, fullname, path=None, target=None):
            if fullname != "gymnasium":
                return None
            sys.meta_path.remove(self)
            spec = importlib.util.find_spec(fullname)
            if spec is None or spec.loader is None:
                return spec
            run = spec.loader.exec_module

            def exec_module(module):
                run(module)
                register()
            spec.loader.exec_module = exec_module
            return spec

    sys.meta_path.insert(0, AfterGymnasium())


_register_gym_ids_when_gymnasium_loads()
