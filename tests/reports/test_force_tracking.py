import math

import numpy as np
import pytest

from reports.force_tracking import aggregate_tracking, force_tracking_stats


def test_perfect_tracking_has_r_one_and_zero_error():
    t = np.linspace(0, 1, 50)
    pred = np.stack([np.where(t > 0.2, 1 + 4 * t, 0.0)] * 5, axis=1)
    st = force_tracking_stats(pred, pred.copy(), threshold=0.5)
    assert st["thumb"]["r"] == pytest.approx(1.0) and st["thumb"]["mae"] == 0.0
    assert st["overall"]["n"] == 5 * st["thumb"]["n"] and st["overall"]["r"] == pytest.approx(1.0)


def test_only_contact_steps_count_and_errors_are_absolute():
    pred = np.zeros((6, 5))
    sensed = np.full((6, 5), 9.0)  # large sensed force where no force is predicted: ignored
    pred[2:, 0] = [1.0, 2.0, 3.0, 4.0]
    sensed[2:, 0] = [2.0, 1.0, 5.0, 3.0]  # errors 1, 1, 2, 1
    st = force_tracking_stats(pred, sensed, threshold=0.5)
    assert st["thumb"]["n"] == 4 and st["thumb"]["mae"] == pytest.approx(1.25)
    assert st["thumb"]["r"] == pytest.approx(np.corrcoef(pred[2:, 0], sensed[2:, 0])[0, 1])
    assert st["overall"]["n"] == 4  # other fingers never predicted in contact
    assert st["thumb"]["mean_sensed"] == pytest.approx(2.75)


def test_sensed_force_that_does_not_follow_gives_low_r_and_large_error():
    rng = np.random.default_rng(0)
    pred = np.tile(np.linspace(1, 10, 200)[:, None], (1, 5))
    sensed = 0.3 + 0.05 * rng.normal(size=pred.shape)  # flat: position control pressing on nothing
    st = force_tracking_stats(pred, sensed, threshold=0.5)
    assert abs(st["overall"]["r"]) < 0.2 and st["overall"]["mae"] > 4


def test_undefined_correlation_is_nan():
    st = force_tracking_stats(np.zeros((10, 5)), np.ones((10, 5)), threshold=0.5)
    assert st["thumb"]["n"] == 0 and math.isnan(st["thumb"]["r"]) and math.isnan(st["thumb"]["mae"])
    const = force_tracking_stats(np.full((10, 5), 2.0), np.linspace(0, 1, 50).reshape(10, 5), 0.5)
    assert math.isnan(const["thumb"]["r"]) and const["thumb"]["n"] == 10
    with pytest.raises(ValueError):
        force_tracking_stats(np.zeros((3, 5)), np.zeros((4, 5)))


def test_aggregate_skips_undefined_r_and_weights_error_by_samples():
    a = force_tracking_stats(np.array([[1.0] * 5, [2.0] * 5, [3.0] * 5]), np.array([[1.0] * 5, [2.0] * 5, [4.0] * 5]))
    b = force_tracking_stats(np.zeros((3, 5)), np.zeros((3, 5)))
    agg = aggregate_tracking([a, b])
    assert agg["thumb"]["trials"] == 2 and agg["thumb"]["trials_with_r"] == 1
    assert agg["thumb"]["r_mean"] == pytest.approx(a["thumb"]["r"])
    assert agg["thumb"]["mae"] == pytest.approx(1 / 3) and agg["overall"]["samples"] == 15
