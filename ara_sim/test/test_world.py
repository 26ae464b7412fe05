"""The world loader: shipped worlds load, bad worlds are refused with a message naming the entry."""

import copy

import numpy as np
import pytest
import yaml

from ara_sim.world import WorldError, load_world, parse_world, resolve_world, shipped_worlds_dir

BASE = {
    "name": "t",
    "surfaces": [
        {
            "name": "floor",
            "normal": [0, 0, 1],
            "vertices": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
            "holes": [{"circle": {"center": [0.5, 0.8, 0], "radius": 0.05}}],
            "rust": [{"circle": {"center": [0.3, 0.3, 0], "radius": 0.05}}],
        },
    ],
    "markers": [{"id": 1, "surface": "floor", "center": [0.7, 0.3, 0], "size": 0.08}],
    "robot": {"surface": "floor", "position": [0.5, 0.5, 0]},
}


def test_shipped_worlds_load_with_expected_geometry():
    names = sorted(p.stem for p in shipped_worlds_dir().glob("*.yaml"))
    assert names == ["ibeam", "step_down", "two_slabs"]
    two = load_world(resolve_world("two_slabs"))
    floor, wall = two.surface("floor"), two.surface("wall")
    assert abs(float(floor.normal @ wall.normal)) < 1e-9  # perpendicular slabs
    np.testing.assert_allclose(wall.normal, [-1, 0, 0], atol=1e-12)  # facing the robot
    step = load_world(resolve_world("step_down"))
    drop = step.surface("upper").origin[2] - step.surface("lower").origin[2]
    assert drop == pytest.approx(0.07)  # the paper's 7 cm step
    beam = load_world(resolve_world("ibeam.yaml"))
    flange = beam.surface("flange_top")
    assert len(flange.holes) == 8
    assert flange.area < 0.36 * 1.6  # holes are subtracted
    for w in (two, step, beam):
        assert w.markers and w.surface_under(w.T_world_start[:3, 3]) is not None
    # the paper's cycle on two_slabs; the step and the flange are beyond this arm (the worlds say why)
    assert two.expect == "cross" and step.expect == beam.expect == "hold"
    assert "reach" in step.expect_why and "reach" in beam.expect_why


def test_surface_frame_and_exact_containment():
    w = parse_world(copy.deepcopy(BASE))
    s = w.surface("floor")
    pts = np.array([[0.5, 0.5, 0], [0.5, 0.8, 0], [0.5, 0.86, 0], [1.2, 0.5, 0], [0.5, 0.5, 0.01]])
    np.testing.assert_array_equal(s.on_steel(pts), [True, False, True, False, False])
    assert s.area == pytest.approx(1 - np.pi * 0.05**2, rel=2e-2)
    # A clockwise ring with normal hint +z is re-oriented, not refused.
    cw = copy.deepcopy(BASE)
    cw["surfaces"][0]["vertices"] = cw["surfaces"][0]["vertices"][::-1]
    np.testing.assert_allclose(parse_world(cw).surface("floor").normal, [0, 0, 1])


def test_marker_pose_follows_opencv_convention():
    w = parse_world(copy.deepcopy(BASE))
    T = w.marker_poses()[1]
    np.testing.assert_allclose(T[:3, 3], [0.7, 0.3, 0.0], atol=1e-12)
    np.testing.assert_allclose(T[:3, 2], [0, 0, 1], atol=1e-12)  # z out of the surface
    corners = w.markers[0].corners_world()
    np.testing.assert_allclose(corners[0], [0.66, 0.34, 0.0], atol=1e-12)  # top-left = (-x, +y)


def _mutate(path, value):
    d = copy.deepcopy(BASE)
    node = d
    for key in path[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


_DELETE = object()

BAD = [
    (("surfaces",), [], "non-empty list"),
    (("robot",), _DELETE, "missing key(s) ['robot']"),
    (("surfaces", 0, "hole"), [], "unknown key(s) ['hole']"),
    (("surfaces", 0, "vertices"), [[0, 0, 0], [1, 0, 0]], "at least 3 vertices"),
    (("surfaces", 0, "vertices"), [[0, 0, 0], [1, 0, 0], [1, 1, 0.05], [0, 1, 0]], "off the surface plane"),
    (("surfaces", 0, "vertices"), [[0, 0, 0], [1, 0, 0], [0.2, 1, 0], [0.8, 1, 0]], "intersects itself"),
    (("surfaces", 0, "vertices"), [[0, 0, 0], [1, 0, 0], [float("nan"), 1, 0], [0, 1, 0]], "not a finite number"),
    (("surfaces", 0, "vertices"), [[0, 0, 0], [1, 0, 0], ["a", 1, 0], [0, 1, 0]], "expected a number"),
    (("surfaces", 0, "normal"), [1, 0, 0], "not perpendicular"),
    (("surfaces", 0, "holes"), [{"circle": {"center": [0.98, 0.5, 0], "radius": 0.05}}], "not wholly inside"),
    (
        ("surfaces", 0, "holes"),
        [{"circle": {"center": [0.5, 0.5, 0], "radius": 0.1}}, {"circle": {"center": [0.55, 0.5, 0], "radius": 0.1}}],
        "overlaps holes[0]",
    ),
    (("surfaces", 0, "holes"), [[[0.2, 0.2, 0.01], [0.3, 0.2, 0.01], [0.3, 0.3, 0.01]]], "off the surface plane"),
    (("surfaces", 0, "rust"), [{"circle": {"center": [0.99, 0.5, 0], "radius": 0.05}}], "outside the surface"),
    (
        ("surfaces", 0, "rust"),
        [
            {
                "polygon": [[0.1, 0.1, 0], [0.2, 0.1, 0], [0.2, 0.2, 0]],
                "circle": {"center": [0.5, 0.5, 0], "radius": 0.01},
            }
        ],
        "exactly one",
    ),
    (("surfaces", 0, "colour"), [300, 0, 0], "not a finite number in [0, 255]"),
    (("markers", 0, "surface"), "wall", "no surface named 'wall'"),
    (("markers", 0, "dictionary"), "DICT_9X9_1", "unknown ArUco dictionary"),
    (("markers", 0, "id"), 50, "not in DICT_4X4_50"),
    (("markers", 0, "center"), [0.97, 0.3, 0], "does not lie wholly on steel"),
    (("markers", 0, "center"), [0.5, 0.76, 0], "does not lie wholly on steel"),  # over the hole
    (("markers", 0, "center"), [0.7, 0.3, 0.1], "off surface 'floor'"),
    (("markers", 0, "x_axis"), [0, 0, 1], "along the surface normal"),
    (("robot", "surface"), "nowhere", "no surface named 'nowhere'"),
    (("robot", "position"), [0.5, 0.8, 0], "not on the steel"),
    (("robot", "position"), [0.5, 0.5, 0.2], "off surface"),
    (("texel_size",), 0.5, "texel_size"),
    (("mission",), {"expect": "fly"}, "must be 'cross' or 'hold'"),
    (("mission",), {"expect": "hold"}, "must say why"),
    (("mission",), {"expect": "hold", "why": "x", "when": 1}, "unknown key(s) ['when']"),
    (("mission",), [], "must be a mapping"),
]


@pytest.mark.parametrize("path,value,message", BAD, ids=[f"{'.'.join(map(str, p))}:{m}" for p, _, m in BAD])
def test_bad_worlds_are_refused_with_a_clear_message(path, value, message):
    with pytest.raises(WorldError) as err:
        parse_world(_mutate(path, value), source="bad.yaml")
    assert message in str(err.value)
    assert "bad.yaml" in str(err.value)


def test_duplicates_and_overlaps_refused():
    d = copy.deepcopy(BASE)
    d["surfaces"].append(copy.deepcopy(d["surfaces"][0]))
    with pytest.raises(WorldError, match="duplicate surface name 'floor'"):
        parse_world(d)
    d = copy.deepcopy(BASE)
    d["markers"].append({"id": 1, "surface": "floor", "center": [0.2, 0.7, 0], "size": 0.05})
    with pytest.raises(WorldError, match="duplicate marker id 1"):
        parse_world(d)
    d = copy.deepcopy(BASE)
    d["markers"].append({"id": 2, "surface": "floor", "center": [0.75, 0.3, 0], "size": 0.05})
    with pytest.raises(WorldError, match="overlaps marker 1"):
        parse_world(d)


def test_files_garbage_and_missing(tmp_path):
    with pytest.raises(WorldError, match="cannot read world file"):
        load_world(tmp_path / "absent.yaml")
    bad = tmp_path / "garbage.yaml"
    bad.write_bytes(b"surfaces: [\x00\xff{{")
    with pytest.raises(WorldError):
        load_world(bad)
    listy = tmp_path / "list.yaml"
    listy.write_text(yaml.safe_dump([1, 2]))
    with pytest.raises(WorldError, match="top level must be a mapping"):
        load_world(listy)
    with pytest.raises(WorldError, match="shipped worlds"):
        resolve_world("no_such_world")
