"""The plain-Python parameter helper: range and type checks, refusals with a reason, describe."""

from __future__ import annotations

import dataclasses
import math

import pytest

from ara_common.params import (
    ParamError,
    Spec,
    check_specs,
    check_value,
    describe,
    field_name,
    markdown_table,
    ros_name,
    updated,
    validate,
)


@dataclasses.dataclass(frozen=True)
class P:
    rate: float = 10.0
    count: int = 3
    enabled: bool = True
    frame: str = "base_link"
    mode: str = "fast"
    drive__max_speed: float = 0.1
    gains: tuple = (1.0, 2.0)


SPECS = {
    "rate": Spec("[Hz] loop rate", 0.1, 100.0),
    "count": Spec("samples", 1, 10),
    "enabled": Spec("on or off"),
    "frame": Spec("frame id", read_only=True),
    "mode": Spec("speed mode", choices=("fast", "slow")),
    "drive__max_speed": Spec("[m/s] top speed", 0.0, 0.5),
    "gains": Spec("[1] gains", 0.0, 10.0),
}


def test_names_map_nested_groups():
    assert ros_name("drive__max_speed") == "drive.max_speed"
    assert field_name("drive.max_speed") == "drive__max_speed"


@pytest.mark.parametrize(
    "name, value, reason",
    [
        ("rate", 0.0, "outside"),
        ("rate", math.nan, "finite"),
        ("rate", math.inf, "finite"),
        ("rate", "10", "number"),
        ("rate", True, "number"),
        ("count", 11, "outside"),
        ("count", 2.5, "integer"),
        ("enabled", 1, "bool"),
        ("frame", "odom", "read-only"),
        ("mode", "medium", "one of"),
        ("gains", [1.0, 11.0], "outside"),
        ("drive.max_speed", -0.1, "outside"),
    ],
)
def test_refusals_say_why(name, value, reason):
    p = P()
    with pytest.raises(ParamError, match=reason):
        updated(p, SPECS, {name: value})
    key = field_name(name)
    assert reason in check_value(name, value, SPECS[key], getattr(p, key))


def test_good_updates_apply_and_unknown_names_are_left_alone():
    p = updated(
        P(), SPECS, {"rate": 20, "drive.max_speed": 0.3, "use_sim_time": True, "mode": "slow", "gains": [3.0, 4.0]}
    )
    assert p.rate == 20.0 and isinstance(p.rate, float)
    assert p.gains == (3.0, 4.0)  # a tuple field stays a tuple (ROS hands back lists)
    assert p.drive__max_speed == 0.3 and p.mode == "slow"
    assert updated(p, SPECS, {"use_sim_time": False}) is p


def test_validate_checks_initial_values_but_lets_read_only_be_set_once():
    assert validate(P(frame="odom"), SPECS).frame == "odom"
    with pytest.raises(ParamError, match="rate"):
        validate(P(rate=1000.0), SPECS)


def test_specs_must_match_the_fields():
    check_specs(P, SPECS)
    with pytest.raises(TypeError, match="rate"):
        check_specs(P, {k: v for k, v in SPECS.items() if k != "rate"})
    with pytest.raises(ValueError):
        Spec("half a range", lo=0.0)
    with pytest.raises(ValueError):
        Spec("inverted", lo=2.0, hi=1.0)


def test_describe_lists_every_parameter_with_range_and_units():
    rows = describe(P, SPECS)
    assert [r[0] for r in rows] == ["rate", "count", "enabled", "frame", "mode", "drive.max_speed", "gains"]
    assert rows[0] == ("rate", "10.0", "[0.1, 100.0]", "[Hz] loop rate")
    assert "read-only" in rows[3][2] and "fast | slow" == rows[4][2]
    table = markdown_table(rows)
    assert table.splitlines()[0].startswith("| parameter |") and "`drive.max_speed`" in table
