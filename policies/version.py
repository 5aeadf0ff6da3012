"""Version of the code that trains and writes checkpoints (no heavy imports)."""

from __future__ import annotations


def package_version() -> str:
    """Installed version of the ``kinedex-bench`` distribution, else ``0+unknown``."""
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("kinedex-bench")
    except (ImportError, PackageNotFoundError):
        return "0+unknown"
