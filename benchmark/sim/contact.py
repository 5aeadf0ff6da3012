"""MuJoCo's native ``contact`` sensor: one builder and one reader for every contact the world reads.

A contact sensor matches the contacts between an object (a geom, a body, or a body's subtree) and
a reference (the same kinds, or anything when None) and reports up to ``num`` of them per step,
each as the fields its ``data`` bits select (MuJoCo's order: found, force (3, contact frame:
normal first), torque, dist, pos, normal, tangent). With ``reduce`` it reports the strongest
contacts first (``MAXFORCE``), the nearest (``MINDIST``), or one net wrench (``NETFORCE``). Reading
it is a slice of ``data.sensordata``, cheap enough for every physics step (docs/stack_notes.md: ~2-3 µs per
sensor, against ~0.35 ms for a Python loop over ``data.contact``).

The sign of the reported normal depends on which side of the contact the object is, so the
reader reports magnitudes: a contact's normal force is compressive by construction.
"""

from __future__ import annotations

import mujoco
import numpy as np

OBJ = mujoco.mjtObj
#: ``data`` bits (mjtConDataField): what each reported contact carries
FOUND, FORCE, TORQUE, DIST, POS, NORMAL, TANGENT = 1, 2, 4, 8, 16, 32, 64
#: ``reduce`` modes
REDUCE_NONE, REDUCE_MINDIST, REDUCE_MAXFORCE, REDUCE_NETFORCE = 0, 1, 2, 3
#: how a sensor names its object and reference
KINDS = {"geom": OBJ.mjOBJ_GEOM, "body": OBJ.mjOBJ_BODY, "subtree": OBJ.mjOBJ_XBODY}
FIELD_WIDTH = {FOUND: 1, FORCE: 3, TORQUE: 3, DIST: 1, POS: 3, NORMAL: 3, TANGENT: 3}


def add_contact_sensor(spec: mujoco.MjSpec, name: str, obj: str, ref: str | None = None, *,
                       obj_kind: str = "subtree", ref_kind: str = "subtree", num: int = 1,
                       reduce: int = REDUCE_MAXFORCE, data: int = FOUND | FORCE):
    """Add a contact sensor on the contacts between ``obj`` and ``ref`` (anything when None);
    ``obj_kind``/``ref_kind`` one of ``geom``, ``body``, ``subtree``."""
    for kind in (obj_kind, ref_kind):
        if kind not in KINDS:
            raise ValueError(f"unknown contact sensor object kind {kind!r}; valid kinds: {', '.join(KINDS)}")
    s = spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=KINDS[obj_kind], objname=obj)
    if ref is not None:
        s.reftype = KINDS[ref_kind]
        s.refname = ref
    s.intprm = np.array([data, reduce, num] + [0] * (len(s.intprm) - 3), dtype=np.int32)
    return s


class ContactReader:
    """Reads a contact sensor that reports at least ``found`` and ``force``: how many contacts
    match, the normal force of each reported slot, their sum and maximum (N, magnitudes)."""

    def __init__(self, model: mujoco.MjModel, name: str):
        sid = model.sensor(name).id
        bits, self.reduce, self.num = (int(v) for v in model.sensor_intprm[sid, :3])
        if not (bits & FOUND and bits & FORCE):
            raise ValueError(f"contact sensor {name!r} must report found and force (data bits {bits})")
        adr, dim = int(model.sensor_adr[sid]), int(model.sensor_dim[sid])
        self.width = dim // self.num
        self.sl = slice(adr, adr + dim)

    def _raw(self, data: mujoco.MjData) -> np.ndarray:
        return data.sensordata[self.sl].reshape(self.num, self.width)

    def count(self, data: mujoco.MjData) -> int:
        """Number of matching contacts (may exceed ``num``, the slots reported)."""
        return int(data.sensordata[self.sl.start])

    def normals(self, data: mujoco.MjData) -> np.ndarray:
        """(num,) normal force magnitude of each reported slot, 0 in empty slots (N)."""
        raw = self._raw(data)
        return np.where(raw[:, 0] > 0, np.abs(raw[:, 1]), 0.0)

    def total(self, data: mujoco.MjData) -> float:
        """Sum of the normal forces of the reported contacts (N)."""
        return float(self.normals(data).sum())

    def max(self, data: mujoco.MjData) -> float:
        """Largest normal force over the reported contacts (N)."""
        return float(self.normals(data).max())

    def net_force(self, data: mujoco.MjData) -> np.ndarray:
        """(3,) the first slot's force vector (with ``REDUCE_NETFORCE``: the net force on the object)."""
        return self._raw(data)[0, 1:4].copy() if self.count(data) else np.zeros(3)
