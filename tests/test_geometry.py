"""Geometry helpers: the wrap onto the torus interval."""

from __future__ import annotations

import numpy as np

from tdesign.geometry import wrap_angle


def test_wrap_angle_lands_in_the_half_open_interval_and_keeps_the_angle() -> None:
    below_pi = np.nextafter(np.pi, 0.0)
    angles = np.array([below_pi, np.pi, -np.pi, np.nextafter(-np.pi, 0.0), 3 * np.pi, -3 * np.pi, 0.0, 2.5,
                       -2.5, 7.0, -7.0, 1e-300])
    wrapped = wrap_angle(angles)
    assert wrapped.dtype == np.float64
    assert np.all(wrapped >= -np.pi)
    assert np.all(wrapped < np.pi)
    # the same angle: a whole number of turns apart, to rounding
    turns = (angles - wrapped) / (2 * np.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-15)
    np.testing.assert_array_equal(wrap_angle([0.0, 2.5, -2.5]), [0.0, 2.5, -2.5])
