"""policies.probes.ApproachProbe: fingertip-to-object surface distance and object lift."""

import mujoco
import numpy as np

import benchmark.env as E
from policies.probes import ApproachProbe


def test_probe_reads_distance_and_lift():
    env = E.make("bottle_picking", hand="xhand", render=False)
    env.reset(seed=1000)
    m, d = env.world.model, env.world.data
    probe = ApproachProbe(m, "bottle", env.world.hand.tip_bodies)
    gap0, rise0 = probe(m, d)
    assert 0.05 < gap0 < 1.0 and rise0 == 0.0  # the hand starts well clear of the bottle
    # carry the bottle (free joint) 2 cm up, to right under the thumb tip: the gap closes, the lift reads 2 cm
    adr = m.jnt_qposadr[m.joint("bottle_free").id]
    tip = d.xpos[m.body(env.world.hand.tip_bodies[0]).id].copy()
    d.qpos[adr : adr + 3] = [tip[0], tip[1], d.qpos[adr + 2] + 0.02]
    mujoco.mj_forward(m, d)
    gap1, rise1 = probe(m, d)
    assert gap1 < gap0 and np.isclose(rise1, 0.02, atol=1e-6)
    env.close()
