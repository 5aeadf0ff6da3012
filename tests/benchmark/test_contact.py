"""The one contact-sensor builder and reader: a resting box's contacts carry its weight."""

import mujoco
import numpy as np
import pytest

from benchmark.sim.contact import (
    FOUND,
    REDUCE_MAXFORCE,
    REDUCE_NETFORCE,
    ContactReader,
    add_contact_sensor,
)

MASS = 0.5


def _model(**sensors):
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    box = spec.worldbody.add_body(name="box", pos=[0, 0, 0.05])
    box.add_freejoint()
    box.add_geom(name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.05], mass=MASS)
    for name, kw in sensors.items():
        add_contact_sensor(spec, name, **kw)
    m = spec.compile()
    d = mujoco.MjData(m)
    for _ in range(500):
        mujoco.mj_step(m, d)
    return m, d


def test_a_resting_box_is_held_up_by_its_weight_whichever_side_is_the_object():
    m, d = _model(pairs={"obj": "box", "ref": None, "obj_kind": "body", "num": 8, "reduce": REDUCE_MAXFORCE},
                  floor={"obj": "floor", "ref": "box", "obj_kind": "geom", "ref_kind": "subtree", "num": 8},
                  net={"obj": "box", "ref": None, "obj_kind": "geom", "reduce": REDUCE_NETFORCE})
    weight = MASS * 9.81
    box, floor = ContactReader(m, "pairs"), ContactReader(m, "floor")
    assert box.count(d) == 4 and floor.count(d) == 4               # the four corners
    assert box.total(d) == pytest.approx(weight, rel=0.02)
    assert floor.total(d) == pytest.approx(weight, rel=0.02)        # magnitudes: the side does not matter
    assert (box.normals(d) >= 0).all() and box.max(d) == pytest.approx(box.normals(d).max())
    assert box.normals(d)[4:].tolist() == [0.0] * 4                 # empty slots read zero
    net = ContactReader(m, "net").net_force(d)
    assert np.linalg.norm(net) == pytest.approx(weight, rel=0.02)


def test_bad_sensors_are_refused_with_what_is_valid():
    with pytest.raises(ValueError, match="valid kinds: geom, body, subtree"):
        _model(s={"obj": "box", "obj_kind": "site"})
    m, _ = _model(s={"obj": "box", "obj_kind": "body", "data": FOUND})
    with pytest.raises(ValueError, match="found and force"):
        ContactReader(m, "s")
