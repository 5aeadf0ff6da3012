"""The action layout is the hand's: [tcp position 3 | rotation vector 3 | actuator targets | 5 forces]."""

import numpy as np
import pytest

import benchmark.env as E
from benchmark.sim.robots import HANDS, get_hand


@pytest.mark.parametrize("name", HANDS.names())
def test_split_and_join_are_inverse_and_the_env_space_uses_the_bounds(name):
    hand = get_hand(name)
    a = np.arange(hand.action_dim, dtype=float)
    pos, rot, q, f = hand.split_action(a)
    assert (len(pos), len(rot), len(q), len(f)) == (3, 3, hand.n_act, 5)
    assert q[0] == 6 and f[0] == 6 + hand.n_act and f[-1] == hand.action_dim - 1
    np.testing.assert_array_equal(hand.join_action(pos, rot, q, f), a)
    batch = np.stack([a, a + 1])
    np.testing.assert_array_equal(hand.split_action(batch)[3], batch[:, hand.force_slice])
    lo, hi = hand.action_bounds()
    assert (lo[hand.force_slice] == 0).all() and (hi[hand.force_slice] == 30).all()
    np.testing.assert_array_equal(lo[hand.hand_slice], [x.lower for x in hand.actuators])
    env = E.make("free_object", hand=name, render=False)
    try:
        np.testing.assert_array_equal(env.action_space.low, lo.astype(np.float32))
        np.testing.assert_array_equal(env.action_space.high, hi.astype(np.float32))
    finally:
        env.close()
