"""S_hc: height within tolerance AND normal within the tilt limit."""

from __future__ import annotations

import numpy as np
import pytest

from ara_perception.height import height_check


def test_level_surface_is_drivable():
    r = height_check([0.4, 0, 0.005], [0, 0, 1], 0.0, 0.02, 10.0)
    assert r.available and r.height_difference == pytest.approx(0.005) and r.tilt_deg < 1e-6


def test_paper_seven_cm_lower_surface_is_not():
    r = height_check([0.4, 0, -0.07], [0, 0, 1], 0.0, 0.02, 10.0)
    assert not r.available and r.height_difference == pytest.approx(-0.07)
    assert "below" in r.reason


def test_wall_at_the_same_height_is_not_drivable():
    r = height_check([0.4, 0, 0.0], [-1, 0, 0], 0.0, 0.02, 10.0)
    assert not r.available and r.tilt_deg == pytest.approx(90.0) and "tilted" in r.reason


@pytest.mark.parametrize("deg,ok", [(5.0, True), (9.9, True), (10.5, False), (30.0, False)])
def test_tilt_limit(deg, ok):
    t = np.radians(deg)
    assert height_check([0, 0, 0], [np.sin(t), 0, np.cos(t)], 0.0, 0.02, 10.0).available == ok
