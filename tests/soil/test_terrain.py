"""Terrain profile: depth, slope and the cut of a tooth path against
hand-computed geometry."""
import math

import numpy as np
import pytest

from hydrasim.soil.terrain import Terrain


def test_depth_and_slope_of_a_sloped_profile():
    t = Terrain([0.0, 4.0, 8.0], [0.0, 1.0, 1.0])      # 14.04 deg up, then level
    assert t.height(2.0) == pytest.approx(0.5)
    assert t.depth(2.0, -0.3) == pytest.approx(0.8)
    assert t.depth(2.0, 0.9) == 0.0                      # above the surface
    assert t.slope(2.0) == pytest.approx(math.atan(0.25))
    assert t.slope(6.0) == pytest.approx(0.0)


def test_a_level_pass_removes_depth_times_length():
    before = Terrain([-2.0, 14.0], [0.0, 0.0])
    x = np.linspace(8.0, 4.0, 200)                       # drag towards the machine at 0.6 m
    after = before.cut(x, np.full_like(x, -0.6))
    assert before.removed_area(after) == pytest.approx(0.6 * 4.0, rel=1e-6)   # 1 um walls
    assert after.height(10.0) == 0.0 and after.height(6.0) == pytest.approx(-0.6)
    # a path above the surface removes nothing
    assert before.removed_area(before.cut(x, np.full_like(x, 0.3))) == 0.0


def test_a_slanted_entry_removes_a_triangle():
    before = Terrain([-2.0, 14.0], [0.0, 0.0])
    after = before.cut([8.0, 6.0], [0.0, -1.0])          # straight in, 1 m deep over 2 m
    assert before.removed_area(after) == pytest.approx(0.5 * 2.0 * 1.0, rel=1e-6)


def test_bad_profiles_are_refused():
    with pytest.raises(ValueError, match="increase"):
        Terrain([0.0, 0.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="terrain_before_m"):
        Terrain.from_meta({})
