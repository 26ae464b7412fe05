"""Quaternions and transforms: round trips (hypothesis), the one validation rule, yaw."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ara_common.transforms import (
    NORM_TOLERANCE,
    QuaternionError,
    TransformError,
    axis_angle_matrix,
    invert_transform,
    make_transform,
    matrix_to_pose,
    matrix_to_quat,
    pose_to_matrix,
    quat_to_matrix,
    rpy_to_matrix,
    unit_quaternion,
    yaw_from_quaternion,
    yaw_matrix,
    yaw_to_quaternion,
)

finite = st.floats(-1.0, 1.0, allow_nan=False)
quats = (
    st.tuples(finite, finite, finite, finite)
    .filter(lambda q: np.linalg.norm(q) > 0.05)
    .map(lambda q: tuple(np.asarray(q) / np.linalg.norm(q)))
)
angles = st.floats(-math.pi, math.pi, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(quats)
def test_quaternion_matrix_round_trip(q):
    R = quat_to_matrix(q)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    q2 = matrix_to_quat(R)
    assert q2[3] >= 0.0
    assert np.linalg.norm(q2) == pytest.approx(1.0)
    # q and -q are the same rotation: the round trip gives one of them, with w >= 0
    assert min(np.linalg.norm(q2 - q), np.linalg.norm(q2 + np.asarray(q))) < 1e-9
    assert np.allclose(quat_to_matrix(q2), R, atol=1e-12)


def test_matrix_matches_the_textbook_formula():
    # The hand-written formula the packages used before: same matrix, same (x, y, z, w) order.
    x, y, z, w = unit_quaternion([0.1, -0.3, 0.5, 0.8])
    expected = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    assert np.allclose(quat_to_matrix([0.1, -0.3, 0.5, 0.8] / np.linalg.norm([0.1, -0.3, 0.5, 0.8])), expected)


@settings(max_examples=200, deadline=None)
@given(angles)
def test_yaw_round_trip(yaw):
    q = yaw_to_quaternion(yaw)
    assert q[3] >= 0.0
    assert math.remainder(yaw_from_quaternion(q) - yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(quat_to_matrix(q), yaw_matrix(yaw), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(angles, st.floats(-0.4, 0.4), st.floats(-0.4, 0.4))
def test_yaw_of_a_tilted_pose_is_its_heading(yaw, pitch, roll):
    R = rpy_to_matrix(roll, pitch, yaw)
    assert yaw_from_quaternion(matrix_to_quat(R)) == pytest.approx(yaw, abs=1e-9)


def test_yaw_accepts_a_message_and_applies_the_rule():
    msg = SimpleNamespace(x=0.0, y=0.0, z=math.sin(0.4), w=math.cos(0.4))
    assert yaw_from_quaternion(msg) == pytest.approx(0.8)
    with pytest.raises(QuaternionError, match="norm"):
        yaw_from_quaternion(SimpleNamespace(x=0.0, y=0.0, z=0.0, w=0.0))  # an unset geometry_msgs pose


@pytest.mark.parametrize(
    "bad, match",
    [
        ([0, 0, 0, 0], "norm"),
        ([0, 0, 0, 2], "norm"),
        ([1, 0, 0, 1], "norm"),  # a typo: norm 1.41
        ([0, 0, 0, 1 + 2 * NORM_TOLERANCE], "norm"),
        ([0, 0, math.nan, 1], "finite"),
        ([0, 0, math.inf, 1], "finite"),
        ([0, 0, 1], "4 finite"),
        ("abcd", "4 numbers"),
        ([[0, 0], [0, 1]], "4 finite"),
    ],
)
def test_one_rule_for_a_quaternion_that_is_not_a_rotation(bad, match):
    with pytest.raises(QuaternionError, match=match):
        quat_to_matrix(bad)
    with pytest.raises(ValueError):  # callers that catch ValueError still do
        unit_quaternion(bad)


def test_rounding_is_normalised_not_refused():
    q = [0.0, 0.0, 0.0, 1.0 + 0.5 * NORM_TOLERANCE]
    assert np.allclose(quat_to_matrix(q), np.eye(3))
    assert np.linalg.norm(unit_quaternion(q)) == pytest.approx(1.0)


def test_matrix_to_quat_refuses_what_is_not_a_rotation():
    with pytest.raises(TransformError, match="not a rotation"):
        matrix_to_quat(np.diag([1.0, 1.0, -1.0]))  # a reflection
    with pytest.raises(TransformError, match="3x3"):
        matrix_to_quat(np.eye(4))
    with pytest.raises(TransformError, match="finite"):
        matrix_to_quat(np.full((3, 3), np.nan))
    # slightly skewed (a published non-unit frame): the nearest rotation's quaternion
    R = rpy_to_matrix(0.1, 0.2, 0.3)
    q = matrix_to_quat(R + 1e-4 * np.ones((3, 3)))
    assert np.linalg.norm(q) == pytest.approx(1.0)
    assert np.allclose(quat_to_matrix(q), R, atol=1e-3)


@settings(max_examples=100, deadline=None)
@given(quats, st.tuples(finite, finite, finite))
def test_pose_transform_round_trip(q, t):
    T = pose_to_matrix(t, q)
    p, q2 = matrix_to_pose(T)
    assert np.allclose(p, t)
    assert np.allclose(pose_to_matrix(p, q2), T, atol=1e-12)
    assert np.allclose(invert_transform(T) @ T, np.eye(4), atol=1e-12)


def test_pose_from_message_fields_and_bad_position():
    pos = SimpleNamespace(x=1.0, y=2.0, z=3.0)
    ori = SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0)
    assert np.allclose(pose_to_matrix(pos, ori), make_transform(np.eye(3), [1, 2, 3]))
    with pytest.raises(TransformError, match="position"):
        pose_to_matrix([0.0, math.nan, 0.0], [0, 0, 0, 1])


def test_rpy_is_the_urdf_convention():
    r, p, y = 0.3, -0.2, 1.1
    Rz = yaw_matrix(y)
    Ry = axis_angle_matrix([0, 1, 0], p)
    Rx = axis_angle_matrix([1, 0, 0], r)
    assert np.allclose(rpy_to_matrix(r, p, y), Rz @ Ry @ Rx)
    with pytest.raises(TransformError):
        axis_angle_matrix([0, 0, 0], 1.0)
    with pytest.raises(TransformError, match="finite"):
        yaw_to_quaternion(math.nan)
