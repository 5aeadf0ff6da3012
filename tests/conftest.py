import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

ROOT = Path(__file__).resolve().parents[1]



@pytest.fixture
def fake_install(tmp_path, monkeypatch):
    """``fake_install(dist, package_dir, entry_points)``: make ``package_dir`` importable and its entry
    points (``{group: {name: "module:attr"}}``) visible through ``importlib.metadata``, as ``pip install``
    would (a ``<dist>-0.1.0.dist-info`` folder on ``sys.path``)."""
    def install(dist: str, package_dir: Path, entry_points: dict[str, dict[str, str]]) -> None:
        info = tmp_path / f"{dist.replace('-', '_')}-0.1.0.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1.0\n")
        (info / "entry_points.txt").write_text("\n".join(
            f"[{group}]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items()) for group, eps in entry_points.items()))
        monkeypatch.syspath_prepend(str(tmp_path))
        monkeypatch.syspath_prepend(str(package_dir))
    return install
