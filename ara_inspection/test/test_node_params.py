"""The inspector's and the live view's parameters on ara_common's typed Spec helper (no DDS)."""

import dataclasses

import pytest
from ara_common.params import ParamError, check_specs, updated, validate

from ara_inspection.inspector_node import SPECS as INSPECTOR_SPECS
from ara_inspection.inspector_node import InspectorParams
from ara_inspection.live_view_node import SPECS as LIVE_VIEW_SPECS
from ara_inspection.live_view_node import LiveViewConfigError, LiveViewParams


@pytest.mark.parametrize("cls, specs", [(InspectorParams, INSPECTOR_SPECS), (LiveViewParams, LIVE_VIEW_SPECS)])
def test_every_field_has_a_spec_and_the_defaults_pass(cls, specs):
    check_specs(cls, specs)
    validate(cls(), specs).validate()


def test_a_nested_name_updates_its_field_and_a_bad_value_is_refused_with_its_name():
    p = InspectorParams()
    assert updated(p, INSPECTOR_SPECS, {"map.threshold": 0.9}).map__threshold == 0.9
    assert updated(p, INSPECTOR_SPECS, {"registration.tolerance": 0.02}).registration().tolerance == 0.02
    with pytest.raises(ParamError, match=r"map\.threshold"):
        updated(p, INSPECTOR_SPECS, {"map.threshold": 1.5})
    with pytest.raises(ParamError, match="read-only"):
        updated(p, INSPECTOR_SPECS, {"map.merge_distance": 0.05})
    with pytest.raises(ParamError, match="not one of"):
        validate(dataclasses.replace(p, image_reliability="sometimes"), INSPECTOR_SPECS)


def test_checks_beyond_the_ranges_stay_in_validate():
    with pytest.raises(ValueError, match="unit quaternion"):
        InspectorParams(camera_to_base__rotation=(0.5, 0.0, 0.0, 0.5)).validate()
    with pytest.raises(LiveViewConfigError, match="image_max_hz"):
        LiveViewParams(image_max_hz=0.0).validate()
    with pytest.raises(ParamError, match="port"):
        validate(LiveViewParams(port=70000), LIVE_VIEW_SPECS)
