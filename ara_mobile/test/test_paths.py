"""Paths: arc length, projection, standard paths, CSV loading, boustrophedon coverage."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_mobile.coverage import CoverageError, _boundary_distance, _inside, boustrophedon
from ara_mobile.paths import (
    STANDARD_PATHS,
    Path,
    PathError,
    arc,
    join,
    load_xy_csv,
    standard_path,
)


def test_polyline_arc_length_points_and_projection():
    p = Path([[0, 0], [1, 0], [1, 1]])
    assert p.length == pytest.approx(2.0)
    assert p.point_at(1.5) == pytest.approx((1.0, 0.5))
    assert p.heading_at(1.5) == pytest.approx(math.pi / 2)
    pr = p.project((0.5, 0.2))
    assert pr.s == pytest.approx(0.5) and pr.cross_track == pytest.approx(0.2)  # left of +x: positive
    assert p.project((0.5, -0.1)).cross_track == pytest.approx(-0.1)
    assert p.corners(math.radians(30)) == [pytest.approx(1.0)]


def test_windowed_projection_follows_a_closed_loop_lap_by_lap():
    c = standard_path("circle")
    # the start point is also the end point: a global projection says s = 0 or s = L at random;
    # with a hint near the end of the lap the windowed search must say the end
    assert c.project((0.0, -0.001), s_hint=c.length - 0.1).s == pytest.approx(c.length, abs=0.01)
    assert c.project((0.0, -0.001), s_hint=0.0).s == pytest.approx(0.0, abs=0.01)


def test_bad_paths_are_refused_with_reason():
    with pytest.raises(PathError, match="two distinct"):
        Path([[0, 0], [0, 0]])
    with pytest.raises(PathError, match="not finite"):
        Path([[0, 0], [np.nan, 1]])
    with pytest.raises(PathError, match="shape"):
        Path([1, 2, 3])
    with pytest.raises(PathError, match="radius"):
        arc((0, 0), 0.0, 0.0, 1.0)


def test_arc_and_join():
    a = arc((0, 1), 1.0, -math.pi / 2, math.pi / 2)
    assert a.length == pytest.approx(math.pi / 2, rel=1e-3)
    assert a.end == pytest.approx((1.0, 1.0), abs=1e-9)
    j = join([[-1, 0], [0, 0]], a)
    assert j.length == pytest.approx(1 + math.pi / 2, rel=1e-3)


@pytest.mark.parametrize("name", STANDARD_PATHS)
def test_standard_paths_start_at_origin_heading_x(name):
    p = standard_path(name)
    assert p.start == pytest.approx((0.0, 0.0), abs=1e-9)
    assert p.heading_at(0.0) == pytest.approx(0.0, abs=0.02)
    assert p.length > 1.5


def test_lemniscate_tightest_radius_is_half_a_metre():
    p = standard_path("lemniscate")  # the analytic samples (resampling adds near-duplicate vertices)
    pts = p.points
    # curvature from three consecutive points
    a, b, c = pts[:-2], pts[1:-1], pts[2:]
    ab, bc, ca = (np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1), np.linalg.norm(a - c, axis=1))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    kappa = 2 * cross / np.maximum(ab * bc * ca, 1e-12)
    assert 1 / kappa.max() == pytest.approx(0.5, rel=0.03)


def test_load_xy_csv(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("0,0\n1.0, 0\n1,1\n")
    assert load_xy_csv(f).length == pytest.approx(2.0)
    f.write_text("x,y\n0,0\n1,0\n")
    with pytest.raises(PathError, match=":1: not a number"):
        load_xy_csv(f)
    f.write_text("0,0,0\n")
    with pytest.raises(PathError, match="two columns"):
        load_xy_csv(f)
    with pytest.raises(PathError, match="cannot read"):
        load_xy_csv(tmp_path / "missing.csv")


def _coverage_fraction(poly, path, swath, margin):
    """Fraction of the polygon's points seen by an axis-aligned swath x swath camera footprint."""
    poly = np.asarray(poly, float)
    lo, hi = poly.min(0), poly.max(0)
    g = np.stack(np.meshgrid(np.linspace(lo[0], hi[0], 90), np.linspace(lo[1], hi[1], 90)), -1).reshape(-1, 2)
    g = g[_inside(poly, g)]
    samples = path.resampled(swath / 10).points
    seen = np.zeros(len(g), bool)
    for q in samples:
        seen |= np.max(np.abs(g - q), axis=1) <= swath / 2 + 1e-9
    return seen.mean(), samples


@pytest.mark.parametrize(
    "poly",
    [
        [[0, 0], [1.2, 0], [1.2, 0.5], [0, 0.5]],  # rectangle (a flange)
        [[0, 0], [1.0, 0], [1.0, 0.3], [0.35, 0.3], [0.35, 0.9], [0, 0.9]],  # L: concave
        [[0, 0], [1.0, 0], [1.0, 0.8], [0.7, 0.8], [0.7, 0.3], [0.3, 0.3], [0.3, 0.8], [0, 0.8]],  # U: two cells
    ],
)
def test_boustrophedon_covers_the_surface_and_keeps_the_margin(poly):
    swath, margin = 0.12, 0.05
    path = boustrophedon(poly, swath, margin, sweep_angle=0.0)
    frac, samples = _coverage_fraction(poly, path, swath, margin)
    assert frac > 0.995, f"only {frac:.3f} of the surface seen"
    p = np.asarray(poly, float)
    assert np.all(_inside(p, samples))
    assert _boundary_distance(p, samples).min() >= margin - 1e-4


def test_boustrophedon_default_direction_is_the_longest_edge_and_rotated_polygons_work():
    th = 0.6
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    poly = (np.array([[0, 0], [2.0, 0], [2.0, 0.4], [0, 0.4]]) @ R.T).tolist()
    path = boustrophedon(poly, 0.15, 0.04)
    # passes along the long side: few turns, segments mostly at heading th (or th + pi)
    h = np.array([path.heading_at(s + 1e-6) for s in path.cum_s[:-1]])
    long_segs = np.diff(path.cum_s) > 0.5
    assert np.allclose(np.abs(np.sin(h[long_segs] - th)), 0.0, atol=1e-6)
    assert len(path) < 20


def test_boustrophedon_refuses_what_cannot_be_driven():
    with pytest.raises(CoverageError, match="no pass fits"):
        boustrophedon([[0, 0], [1, 0], [1, 0.05], [0, 0.05]], 0.1, 0.05)
    with pytest.raises(CoverageError):
        boustrophedon([[0, 0], [1, 0], [2, 0]], 0.1, 0.0)
    with pytest.raises(CoverageError, match="swath"):
        boustrophedon([[0, 0], [1, 0], [1, 1]], 0.0, 0.0)


_coord = st.floats(-5.0, 5.0, allow_nan=False)


@settings(max_examples=60, deadline=None, database=None)  # no .hypothesis folder in the repo
@given(pts=st.lists(st.tuples(_coord, _coord), min_size=2, max_size=8), q=st.tuples(_coord, _coord))
def test_projection_is_the_closest_point(pts, q):
    try:
        p = Path(pts)
    except PathError:
        return  # all points coincide
    pr = p.project(q)
    dense = p.resampled(0.01).points
    best = np.min(np.hypot(*(dense - np.array(q)).T))
    assert abs(pr.cross_track) <= best + 1e-9
    assert abs(pr.cross_track) == pytest.approx(p.distance(q), abs=1e-9)
    assert p.point_at(pr.s) == pytest.approx((pr.x, pr.y), abs=1e-9)
