"""Part "core": GridGeometry against the convention's analytic answer (gx = floor(x / res))."""

import math

import numpy as np
import pytest

import offroad


def test_cell_of_is_floor_of_x_over_resolution_for_negative_and_positive_points():
    rng = np.random.default_rng(20261220)
    print("seed 20261220")
    g = offroad.GridGeometry.centred_on(-3.3, 7.9, 64, 0.2)
    assert (g.width, g.height, g.resolution_m) == (64, 64, 0.2)
    for x, y in rng.uniform(-20.0, 20.0, size=(500, 2)):
        ix, iy = g.cell_of(float(x), float(y))
        assert ix == math.floor(x / 0.2) - g.origin_gx
        assert iy == math.floor(y / 0.2) - g.origin_gy


def test_centred_on_puts_the_centre_point_in_cell_n_over_2():
    g = offroad.GridGeometry.centred_on(10.05, -4.95, 100, 0.1)
    assert g.cell_of(10.05, -4.95) == (50, 50)
    cx, cy = g.cell_center(50, 50)
    assert cx == pytest.approx(10.05) and cy == pytest.approx(-4.95)
    assert g.origin_x_m == pytest.approx((math.floor(10.05 / 0.1) - 50) * 0.1)
    assert g.contains(0, 99) and not g.contains(100, 0) and not g.contains(-1, 5)


def test_exception_types_form_the_documented_hierarchy():
    assert issubclass(offroad.InvalidParameter, offroad.Error)
    assert issubclass(offroad.InvalidParameter, ValueError)
    assert issubclass(offroad.ParseError, offroad.Error)
    assert issubclass(offroad.ParseError, ValueError)
    assert issubclass(offroad.Error, RuntimeError)


def test_pose2_holds_its_three_numbers():
    p = offroad.Pose2(1.5, -2.0, 0.25)
    assert tuple(p) == (1.5, -2.0, 0.25)
    assert p == offroad.Pose2(x=1.5, y=-2.0, yaw=0.25)
    p.yaw = -3.0
    assert p.yaw == -3.0
