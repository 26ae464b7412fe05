"""The enums are the ara_msgs constants: same names, same values, none missing on either side."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from ara_msgs.action import InchwormJump
from ara_msgs.msg import MagnetState, RobotMode, SurfaceAssessment

from ara_common.enums import Foot, MagnetMode, MissionState, SurfaceMode


def _msg_constants(cls, names):
    return {n: getattr(cls, n) for n in names}


@pytest.mark.parametrize(
    "enum, msg, names",
    [
        (Foot, MagnetState, ["FRONT", "REAR"]),
        (Foot, InchwormJump.Goal, ["FRONT", "REAR"]),
        (MagnetMode, MagnetState, ["UNTOUCHED", "TOUCHED", "MOVING", "FAULT"]),
        (MissionState, RobotMode, ["IDLE", "MOBILE", "ASSESS", "INCHWORM", "HOLD", "DONE", "APPROACH"]),
        (SurfaceMode, SurfaceAssessment, ["MOBILE", "INCHWORM", "HOLD"]),
    ],
    ids=lambda v: getattr(v, "__name__", None),
)
def test_enum_equals_the_message_constants(enum, msg, names):
    assert {e.name: int(e) for e in enum} == _msg_constants(msg, names)


def _uint8_constants(path: Path) -> dict[str, int]:
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^uint8 ([A-Z_]+)=(\d+)", path.read_text(), re.M)}


def test_no_message_constant_is_missing():
    # A constant added to RobotMode.msg (as APPROACH was) must be added to MissionState too.
    # The .msg files installed with the generated Python (a colcon install or the venv's share/).
    import ara_msgs

    share = next(
        p / "share" / "ara_msgs"
        for p in Path(ara_msgs.__file__).resolve().parents
        if (p / "share" / "ara_msgs" / "msg" / "RobotMode.msg").is_file()
    )
    assert _uint8_constants(share / "msg" / "RobotMode.msg") == {e.name: int(e) for e in MissionState}
    assert _uint8_constants(share / "msg" / "SurfaceAssessment.msg") == {e.name: int(e) for e in SurfaceMode}
    assert _uint8_constants(share / "msg" / "MagnetState.msg") == {
        **{e.name: int(e) for e in Foot},
        **{e.name: int(e) for e in MagnetMode},
    }


def test_foot_helpers():
    assert Foot.FRONT.other is Foot.REAR and Foot.REAR.other is Foot.FRONT
    assert Foot.FRONT.frame == "foot_front" and Foot.REAR.frame == "foot_rear"
    assert Foot(1) is Foot.REAR
    with pytest.raises(ValueError):
        Foot(2)
