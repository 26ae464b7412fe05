"""The node's parameters on ara_common's Spec helper: the same names, defaults, ranges and
choices as ``ara-assess``; bad values and bad combinations refused with the reason."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from ara_common.params import ParamError, check_specs, ros_name, updated, validate

from ara_perception.assessor_params import SPECS, SurfaceAssessorParams
from ara_perception.params import AREA_METHODS, PARAM_NAMES, RANGES, REACH_METHODS, AssessorParams, load_yaml

CONFIG = Path(__file__).resolve().parents[1] / "config" / "surface_assessor.yaml"


def test_one_typed_frozen_dataclass_with_a_spec_per_parameter():
    check_specs(SurfaceAssessorParams, SPECS)
    names = [ros_name(f.name) for f in dataclasses.fields(SurfaceAssessorParams)]
    assert names == list(PARAM_NAMES)
    p = SurfaceAssessorParams()
    validate(p, SPECS)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.foot__length = 0.3
    assert p.core() == AssessorParams()
    assert SurfaceAssessorParams.from_core(load_yaml(CONFIG)) == p  # the shipped YAML: the defaults
    for name, (lo, hi) in RANGES.items():
        spec = SPECS[name.replace(".", "__")]
        assert (spec.lo, spec.hi) == (lo, hi), name
        assert spec.description, name
    assert SPECS["area__method"].choices == AREA_METHODS
    assert SPECS["reach__method"].choices == REACH_METHODS
    assert isinstance(p.camera_to_base__rotation, tuple) and isinstance(p.ransac__iterations, int)


@pytest.mark.parametrize(
    "changes,match",
    [
        ({"foot.length": -0.5}, r"foot.length=-0.5 outside \[0.01, 2.0\]"),
        ({"foothold.max_gap": 0.5}, "foothold.max_gap"),
        ({"voxel_size": float("nan")}, "voxel_size must be finite"),
        ({"area.method": "magic"}, "area.method='magic' is not one of"),
        ({"reach.method": "maybe"}, "reach.method"),
        ({"ransac.iterations": 2.5}, "ransac.iterations must be an integer"),
        ({"foot.width": "wide"}, "foot.width must be a number"),
    ],
)
def test_bad_updates_are_refused_with_the_reason(changes, match):
    with pytest.raises(ParamError, match=match):
        updated(SurfaceAssessorParams(), SPECS, changes)


@pytest.mark.parametrize(
    "changes,match",
    [
        ({"passthrough.min": [0.0, 0.0, 1.0], "passthrough.max": [1.0, 1.0, 0.5]}, "below"),
        ({"camera_to_base.rotation": [0.0, 0.0, 0.0, 2.0]}, "unit quaternion"),
        ({"passthrough.min": [0.0, 0.0]}, "3 numbers"),
        ({"foothold.cell_size": 0.05, "foot.length": 0.1}, "too coarse"),
    ],
)
def test_bad_combinations_are_refused_by_core(changes, match):
    candidate = updated(SurfaceAssessorParams(), SPECS, changes)  # each value alone is fine
    with pytest.raises(ParamError, match=match):
        candidate.core()


def test_an_accepted_update_reaches_the_pipeline_parameters():
    changes = {"height.tolerance": 0.1, "voxel_size": 0, "passthrough.max": [1, 1, 2]}
    p = updated(SurfaceAssessorParams(), SPECS, changes)
    core = p.core()
    assert core.height_tolerance == 0.1 and isinstance(core.voxel_size, float)
    assert core.passthrough_max == [1.0, 1.0, 2.0]
    assert updated(p, SPECS, {"use_sim_time": True}) is p  # another owner's parameter: ignored
