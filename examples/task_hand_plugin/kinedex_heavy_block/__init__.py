"""Example third-party task and hand for kinedex-bench, found through entry points::

    [project.entry-points."kinedex_bench.tasks"]
    heavy_block = "kinedex_heavy_block:HeavyBlock"

    [project.entry-points."kinedex_bench.hands"]
    xhand_weak = "kinedex_heavy_block:XHAND_WEAK"

``heavy_block`` is ``free_object``'s lift with a 300 g block (a task is a :class:`benchmark.tasks.Task`
subclass with a ``name``, ``Params``, ``description``, scene building, a status and a skill; here
the parent's are reused). ``xhand_weak`` is the XHand with every finger servo at half its stiffness
(a :class:`benchmark.sim.robots.HandSpec`; a hand with its own kinematics sets ``urdf`` and
``hand_urdf`` to its files, arm included, as ``python -m benchmark.sim.robots`` writes them for
the built-ins). After ``pip install -e examples/task_hand_plugin`` both work wherever a built-in
does: ``kinedex-bench list``, ``kinedex-bench oracle --task heavy_block --hand xhand_weak``, the
gymnasium id ``kinedex/heavy_block-xhand_weak-v0``, the pipeline's profiles.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from benchmark.sim.robots import ASSETS, get_hand
from benchmark.tasks.free_object import FreeObject, FreeObjectParams


@dataclass
class HeavyBlockParams(FreeObjectParams):
    mass: float = 0.30              # kg, a 3x3x8 cm block of steel-weighted wood (example value)


class HeavyBlock(FreeObject):
    name = "heavy_block"
    Params = HeavyBlockParams
    description = "pick a 300 g 3x3x8 cm block up and hold it 8 cm above the table"
    hands = ("xhand", "inspire", "xhand_weak")


_xhand = get_hand("xhand")
XHAND_WEAK = replace(
    _xhand, name="xhand_weak",
    actuators=tuple(replace(a, kp=0.5 * a.kp) for a in _xhand.actuators),
    urdf=str(ASSETS / "panda_xhand.urdf"), hand_urdf=str(ASSETS / "xhand.urdf"),
)
