"""Stamp helpers: exact conversions both ways, duck-typed, clear errors."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
from builtin_interfaces.msg import Time
from hypothesis import given
from hypothesis import strategies as st

from ara_common.stamps import (
    StampError,
    is_zero,
    seconds_to_stamp,
    split_seconds,
    stamp_to_nanoseconds,
    stamp_to_seconds,
)


def test_message_and_duck_typed_stamps():
    assert stamp_to_seconds(Time(sec=12, nanosec=500_000_000)) == 12.5
    assert stamp_to_seconds(SimpleNamespace(sec=3, nanosec=1)) == pytest.approx(3.000000001)
    assert stamp_to_nanoseconds(Time(sec=2, nanosec=7)) == 2_000_000_007
    assert is_zero(Time()) and not is_zero(Time(nanosec=1))


@given(st.integers(0, 2**31 - 1), st.integers(0, 999_999_999))
def test_nanoseconds_survive_the_round_trip(sec, nanosec):
    t = seconds_to_stamp(stamp_to_nanoseconds(SimpleNamespace(sec=sec, nanosec=nanosec)) / 1e9)
    assert isinstance(t, Time)
    # a double holds ~16 digits: 2**31 s with ns resolution rounds by at most a few hundred ns
    assert abs(stamp_to_nanoseconds(t) - (sec * 10**9 + nanosec)) <= 512


def test_split_carries_into_seconds():
    assert split_seconds(1.9999999999) == (2, 0)  # rounds to the nearest ns, never nanosec = 1e9
    assert split_seconds(0.0) == (0, 0)
    target = SimpleNamespace(sec=-1, nanosec=-1)
    assert seconds_to_stamp(4.25, into=target) is target and (target.sec, target.nanosec) == (4, 250_000_000)


@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf, "soon", None])
def test_bad_times_are_refused(bad):
    with pytest.raises(StampError):
        seconds_to_stamp(bad)


def test_not_a_stamp():
    with pytest.raises(StampError, match="sec and nanosec"):
        stamp_to_seconds(SimpleNamespace(seconds=1.0))
    with pytest.raises(StampError):
        stamp_to_nanoseconds(object())
