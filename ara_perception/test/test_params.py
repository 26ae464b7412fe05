"""Parameters: nested and dotted YAML, the shipped config, refusals."""

from __future__ import annotations

from pathlib import Path

import pytest

from ara_perception.params import PARAM_NAMES, AssessorParams, ParameterError, from_dict, load_yaml, parse_assignment

CONFIG = Path(__file__).resolve().parents[1] / "config" / "surface_assessor.yaml"


def test_shipped_config_holds_the_lab_defaults():
    p = load_yaml(CONFIG)
    assert p == AssessorParams()
    assert (p.foot_length, p.foot_width, p.boundary_slice_width) == (0.24, 0.28, 0.02)
    # no voxel grid (the foothold raster is the grid), RANSAC on a subsample, 2 cm gaps bridged
    assert (p.voxel_size, p.ransac_sample_points, p.foothold_max_gap) == (0.0, 4096, 0.02)
    assert (p.ransac_distance_threshold, p.area_candidates, p.area_neighbors, p.area_tolerance) == (0.01, 5, 3, 0.02)
    assert p.area_method == "footprint"
    assert set(p.to_dict()) == set(PARAM_NAMES)


def test_nested_and_dotted_yaml_agree(tmp_path):
    nested = tmp_path / "n.yaml"
    nested.write_text(
        "surface_assessor:\n  ros__parameters:\n    foot:\n      length: 0.3\n"
        "    area: {method: paper}\n    passthrough: {max: [1, 1, 2]}\n"
    )
    dotted = tmp_path / "d.yaml"
    dotted.write_text(
        "/**:\n  ros__parameters:\n    foot.length: 0.3\n    area.method: paper\n    passthrough.max: [1.0, 1.0, 2.0]\n"
    )
    a, b = load_yaml(nested), load_yaml(dotted)
    assert a == b and a.foot_length == 0.3 and a.area_method == "paper"
    assert a.passthrough_max == [1.0, 1.0, 2.0]


@pytest.mark.parametrize(
    "values,match",
    [
        ({"foot.length": -0.1}, "foot.length"),
        ({"voxel_size": float("nan")}, "voxel_size"),
        ({"area.method": "magic"}, "area.method"),
        ({"ransac.iterations": 2.5}, "integer"),
        ({"camera_to_base.rotation": [0, 0, 0, 2]}, "unit quaternion"),
        ({"passthrough.min": [0, 0, 1], "passthrough.max": [1, 1, 0.5]}, "below"),
        ({"passthrough.min": [0, 0]}, "3 numbers"),
        ({"fooot.length": 0.3}, "unknown parameter"),
        ({"foot.width": "wide"}, "number"),
        ({"foothold.cell_size": 0.05, "foot.length": 0.1}, "too coarse"),
        ({"foothold.max_gap": 0.5}, r"foothold.max_gap=0.5 outside \[0.0, 0.1\]"),
        ({"foothold.max_gap": -0.01}, "foothold.max_gap"),
        ({"ransac.sample_points": 1.5}, "integer"),
        ({"ransac.sample_points": -1}, "ransac.sample_points"),
    ],
)
def test_absurd_values_are_refused(values, match):
    with pytest.raises(ParameterError, match=match):
        from_dict(values)


def test_assignment_parsing():
    assert parse_assignment("foot.length=0.3") == ("foot.length", 0.3)
    assert parse_assignment("passthrough.min=[0,0,0.4]") == ("passthrough.min", [0, 0, 0.4])
    assert parse_assignment("area.method=paper") == ("area.method", "paper")
    with pytest.raises(ParameterError):
        parse_assignment("foot.length")


def test_unreadable_yaml(tmp_path):
    p = tmp_path / "x.yaml"
    p.write_text("surface_assessor: [unclosed")
    with pytest.raises(ParameterError, match="cannot read"):
        load_yaml(p)
