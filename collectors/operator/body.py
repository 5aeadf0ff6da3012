"""The kinesthetic teacher's body as the cameras see it: forearms and both hands as visual-only
mocap bodies (skin colour, geom group 5, ``contype = conaffinity = 0``, geom names ``operator_*``).

Hand-over-hand teaching: the operator's right hand lies on the back of the robot palm with a finger
segment over each robot finger link (the straps), the forearm running from the wrist back and up
towards the operator's elbow; the left hand holds the robot thumb (a segment over each thumb link,
the left palm beside the thumb's base) with its forearm. The poses follow the robot's link poses
and are set at the render rate (:meth:`OperatorBodies.update`); they never touch the physics.

Sizes: adult hand and forearm, ANSUR II-like means [EST]: palm 85 x 24 x 95 mm, finger segments
17 mm thick, forearm 260 mm long and 70 mm across.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from benchmark.sim.geometry import mat_to_quat
from benchmark.sim.robots import FINGERS, HandSpec
from benchmark.sim.robots.hands import DESCRIPTIONS

SKIN = (0.87, 0.68, 0.55, 1.0)
GROUP = 5
PREFIX = "operator_"
FINGER_RADIUS = 0.0085      # m, human finger segment
FOREARM_RADIUS = 0.035
FOREARM_LENGTH = 0.26
#: forearm directions in the palm frame (from the wrist towards the elbow): back along the hand,
#: lifted off the back of the hand (wrist extension) and turned to the operator's side (-y)
RIGHT_FOREARM_DIR = (-0.55, -0.45, -0.70)
LEFT_FOREARM_DIR = (0.10, -0.75, -0.65)


@dataclass
class Part:
    """One mocap body: ``attach`` robot body, pose of the geom in that body's frame (``pos``,
    ``quat``), geom ``kind``/``size``. Forearms (``direction`` set) start at ``pos`` and run
    along ``direction`` (attach frame)."""

    name: str
    attach: str
    kind: str
    size: tuple
    pos: tuple
    quat: tuple = (1.0, 0.0, 0.0, 0.0)
    direction: tuple | None = None


def _z_to(d) -> np.ndarray:
    """Rotation matrix whose z axis is ``d``."""
    z = np.asarray(d, dtype=float)
    z = z / np.linalg.norm(z)
    a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def layout(hand: HandSpec) -> list[Part]:
    links, _ = DESCRIPTIONS[hand.name]()
    by_name = {lk.name: lk for lk in links}
    palm = by_name[hand.palm_body]
    pbox = next(g for g in palm.geoms if g.kind == "box")
    back = -pbox.size[0] / 2                 # the back of the palm (-x)
    top = pbox.xyz[2] + pbox.size[2] / 2
    parts = [Part("rhand", hand.palm_body, "box", (0.012, 0.0425, 0.045), (back - 0.013, 0.0, top - 0.045))]
    wrist = np.array([back - 0.016, 0.0, top - 0.095])
    parts.append(Part("rforearm", hand.palm_body, "capsule", (FOREARM_RADIUS, FOREARM_LENGTH / 2), tuple(wrist),
                      direction=RIGHT_FOREARM_DIR))
    prefix = hand.palm_body[: -len("palm")]
    for finger in FINGERS:
        side = "l" if finger == "thumb" else "r"
        for lk in links:
            if not lk.name.startswith(f"{prefix}{finger}_") or not lk.geoms:
                continue
            g = lk.geoms[0]
            r, length = g.size[0] / 2, g.size[2]
            parts.append(Part(f"{side}{finger}_{lk.name[len(prefix):-len('_link')]}", lk.name, "capsule",
                              (FINGER_RADIUS, max(length / 2 - FINGER_RADIUS * 0.5, 0.002)),
                              (-(r + FINGER_RADIUS + 0.001), 0.0, length / 2)))
    thumb_base = next(lk for lk in links if lk.name.startswith(f"{prefix}thumb_") and lk.geoms)
    tg = thumb_base.geoms[0]
    parts.append(Part("lhand", thumb_base.name, "box", (0.012, 0.040, 0.045),
                      (-(tg.size[0] / 2 + 0.014), 0.0, 0.0)))
    parts.append(Part("lforearm", thumb_base.name, "capsule", (FOREARM_RADIUS, FOREARM_LENGTH / 2),
                      (-(tg.size[0] / 2 + 0.014), 0.0, -0.04), direction=LEFT_FOREARM_DIR))
    return parts


class OperatorBodies:
    """Scene hook + pose updates for the operator's visual bodies."""

    def __init__(self, hand: HandSpec):
        self.hand = hand
        self.parts = layout(hand)
        self._bound = None

    # called by benchmark.sim.scene.build_spec as hook(spec, hand)
    def __call__(self, spec: mujoco.MjSpec, hand: HandSpec) -> None:
        if hand.name != self.hand.name:
            raise ValueError(f"operator bodies laid out for {self.hand.name!r}, scene has {hand.name!r}")
        # the robot URDF sets discardvisual="true", which would drop these visual-only geoms (the URDF
        # itself has collision geoms only, so keeping visual geoms changes nothing else)
        spec.compiler.discardvisual = False
        kinds = {"box": mujoco.mjtGeom.mjGEOM_BOX, "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE}
        for part in self.parts:
            b = spec.worldbody.add_body(name=f"{PREFIX}{part.name}", mocap=True, pos=[0, 0, -1])
            g = b.add_geom(name=f"{PREFIX}{part.name}", type=kinds[part.kind], size=(list(part.size) + [0.0, 0.0])[:3],
                           rgba=list(SKIN))
            g.contype = g.conaffinity = 0
            g.group = GROUP
            g.mass = 0.0
            g.density = 0.0

    def bind(self, model: mujoco.MjModel) -> None:
        mocap, attach = [], []
        for part in self.parts:
            bid = model.body(f"{PREFIX}{part.name}").id
            mocap.append(int(model.body_mocapid[bid]))
            attach.append(model.body(part.attach).id)
        self._bound = (model, np.array(mocap), np.array(attach))

    def geom_ids(self, model: mujoco.MjModel) -> np.ndarray:
        return operator_geom_ids(model)

    def update(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Set the mocap poses from the robot's current link poses (``data.xpos``/``xmat``)."""
        if self._bound is None or self._bound[0] is not model:
            self.bind(model)
        _, mocap, attach = self._bound
        for part, mid, bid in zip(self.parts, mocap, attach):
            R = data.xmat[bid].reshape(3, 3)
            p = data.xpos[bid] + R @ np.asarray(part.pos)
            if part.direction is not None:
                Rz = _z_to(R @ np.asarray(part.direction))
                data.mocap_pos[mid] = p + Rz[:, 2] * (FOREARM_LENGTH / 2)
                data.mocap_quat[mid] = mat_to_quat(Rz)
            else:
                data.mocap_pos[mid] = p
                q = np.empty(4)
                mujoco.mju_mulQuat(q, data.xquat[bid], np.asarray(part.quat, dtype=float))
                data.mocap_quat[mid] = q


def operator_geom_ids(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the geoms named ``operator_*`` (the operator's bodies)."""
    return np.array([i for i in range(model.ngeom) if (model.geom(i).name or "").startswith(PREFIX)], dtype=np.int64)


__all__ = ["GROUP", "OperatorBodies", "PREFIX", "SKIN", "layout", "operator_geom_ids"]
