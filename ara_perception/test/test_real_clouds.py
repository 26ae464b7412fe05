"""Real sensor clouds (../shared/data/clouds): known plane answers, and the pipeline on them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ara_perception.assessment import assess
from ara_perception.cloud_io import finite_points, read_pcd
from ara_perception.params import from_dict
from ara_perception.plane import extract_planes

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
CLOUDS = DATA / "clouds"
pytestmark = pytest.mark.skipif(not DATA.is_dir(), reason="../shared/data not present")

WIDE = {"passthrough.min": [-10, -10, -10], "passthrough.max": [10, 10, 10]}


def _points(name):
    return finite_points(read_pcd(CLOUDS / name).points)[0]


def test_sac_plane_test_matches_pcl():
    pts = _points("sac_plane_test.pcd")
    pl = extract_planes(pts, 0.03, 1000, seed=1, max_planes=1)[0]
    abc = pl.normal / pl.offset  # PCL's (a/d, b/d, c/d)
    np.testing.assert_allclose(abc, [-0.8964, -0.5868, -1.208], atol=0.1)
    assert pl.inlier_count > 2000


def test_fragment_dominant_plane():
    pts = _points("fragment.pcd")
    pl = extract_planes(pts, 0.01, 1000, seed=1, max_planes=1)[0]
    ref_n, ref_d = np.array([-0.057, -0.100, 0.993]), -1.059
    assert abs(pl.normal @ ref_n) > 0.995
    np.testing.assert_allclose(pl.normal / pl.offset, ref_n / ref_d, atol=0.02)
    assert pl.inlier_count == pytest.approx(58_600, rel=0.05)


@pytest.mark.parametrize(
    "name,inliers", [("table_scene_mug_stereo_textured.pcd", 124_000), ("milk_cartoon_all_small_clorox.pcd", 198_000)]
)
def test_table_scenes_dominant_plane(name, inliers):
    pts = _points(name)
    pl = extract_planes(pts, 0.01, 300, seed=1, max_planes=1)[0]
    assert pl.inlier_count == pytest.approx(inliers, rel=0.05)
    # normal towards the sensor at the origin
    assert pl.normal @ (-pl.centroid) > 0


def test_office_scene_several_planes_and_the_pipeline():
    pts = read_pcd(CLOUDS / "office1.pcd").points
    a = assess(pts, from_dict(WIDE | {"voxel_size": 0.01}))
    assert a.plane_available and a.plane_count >= 2
    assert a.input_points == 640 * 480 and a.dropped_points > 0
    assert a.mode in ("mobile", "inchworm", "hold") and a.reason
    if a.foot_position is not None:
        assert np.isfinite(a.foot_position).all()


def test_table_scene_pipeline_reproducible():
    pts = read_pcd(CLOUDS / "table_scene_mug_stereo_textured.pcd").points
    p = from_dict(WIDE)
    a, b = assess(pts, p), assess(pts, p)
    assert a.plane.inliers == b.plane.inliers
    np.testing.assert_array_equal(a.plane.normal, b.plane.normal)
