"""Robot descriptions (Panda arm, xhand, inspire) and the URDF files generated from them.

``benchmark/assets/<hand>.urdf`` (hand alone, for placo) and ``panda_<hand>.urdf`` (arm + hand,
for MuJoCo and Pinocchio) are written by ``python -m benchmark.sim.robots``; a test checks that
the committed files equal what the descriptions generate.
"""

from __future__ import annotations

from pathlib import Path

from benchmark.registry import Registry

from . import panda
from .hands import DESCRIPTIONS, FINGERS, SPECS, Actuator, HandSpec
from .urdf import Joint, write_urdf

ASSETS = Path(__file__).resolve().parents[2] / "assets"

#: built-in hands, then third-party ones from the entry-point group ``kinedex_bench.hands``
HANDS: Registry[HandSpec] = Registry("hand", "kinedex_bench.hands")
for _name, _spec in SPECS.items():
    HANDS.register(_name, _spec)


def get_hand(name: str) -> HandSpec:
    return HANDS.get(name)


def hand_urdf_text(name: str) -> str:
    links, joints = DESCRIPTIONS[name]()
    return write_urdf(name, links, joints)


def arm_hand_urdf_text(name: str) -> str:
    spec = SPECS[name]
    links, joints = panda.panda_links_joints()
    hl, hj = DESCRIPTIONS[name]()
    mount = Joint(f"{name}_mount", "panda_flange", spec.palm_body, "fixed", (0, 0, 0), spec.mount_rpy)
    return write_urdf(f"panda_{name}", links + hl, joints + [mount] + hj)


def generated_files() -> dict[str, str]:
    out = {}
    for name in DESCRIPTIONS:
        out[f"{name}.urdf"] = hand_urdf_text(name)
        out[f"panda_{name}.urdf"] = arm_hand_urdf_text(name)
    return out


def urdf_path(hand: str, with_arm: bool = True) -> Path:
    """The URDF of ``hand`` mounted on the Panda (``with_arm``) or alone: a plugin hand's own files
    (``HandSpec.urdf`` / ``hand_urdf``), else the generated asset of a built-in."""
    spec = get_hand(hand)
    own = spec.urdf if with_arm else spec.hand_urdf
    if own:
        return Path(own)
    return ASSETS / (f"panda_{hand}.urdf" if with_arm else f"{hand}.urdf")


def write_assets() -> list[Path]:
    ASSETS.mkdir(parents=True, exist_ok=True)
    paths = []
    for fname, text in generated_files().items():
        p = ASSETS / fname
        p.write_text(text)
        paths.append(p)
    return paths


__all__ = ["ASSETS", "FINGERS", "HANDS", "Actuator", "HandSpec", "get_hand", "panda", "urdf_path",
           "write_assets", "generated_files"]
