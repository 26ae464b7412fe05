"""ara_msgs: the interfaces build, import, keep their constants, and cross DDS between processes."""

from __future__ import annotations

from pathlib import Path

import pytest

from ara_harness import NodeStartError

NODES = Path(__file__).parent / "nodes"


def test_interfaces_import_with_their_constants():
    from ara_msgs.action import InchwormJump, TrackPath
    from ara_msgs.msg import DefectSummary, MagnetState, RobotMode, SurfaceAssessment
    from ara_msgs.srv import AssessSurface, SetMagnetMode

    assert (SurfaceAssessment.MOBILE, SurfaceAssessment.INCHWORM, SurfaceAssessment.HOLD) == (0, 1, 2)
    assert (MagnetState.FRONT, MagnetState.REAR) == (0, 1)
    assert (MagnetState.UNTOUCHED, MagnetState.TOUCHED, MagnetState.MOVING, MagnetState.FAULT) == (0, 1, 2, 3)
    assert RobotMode.HOLD != RobotMode.MOBILE
    state = MagnetState()
    assert len(state.distance_mm) == 2
    assert SetMagnetMode.Request().setpoint_mm == pytest.approx(-1.0)
    assert hasattr(SetMagnetMode.Response(), "state")
    assert AssessSurface.Response().assessment.mode == SurfaceAssessment.MOBILE
    assert InchwormJump.Goal().target_foot_pose.header is not None
    assert type(InchwormJump.Result().executed_trajectory).__name__ == "JointTrajectory"
    assert TrackPath.Feedback().progress == 0.0
    assert DefectSummary().regions == []


def test_field_names_used_across_the_suite():
    from ara_msgs.msg import SurfaceAssessment

    fields = set(SurfaceAssessment.get_fields_and_field_types())
    required = {
        "header",
        "plane_available",
        "area_available",
        "height_available",
        "switch_value",
        "mode",
        "foot_pose",
        "plane_normal",
        "plane_centroid",
        "height_difference",
        "inlier_count",
        "reason",
    }
    assert required <= fields


@pytest.fixture
def echo_server(launch_node):
    return launch_node(str(NODES / "echo_server.py"), name="echo_server")


def test_service_round_trip_between_processes(ros, echo_server):
    from ara_msgs.msg import MagnetState
    from ara_msgs.srv import SetMagnetMode

    client = ros.client(SetMagnetMode, "set_magnet_mode")
    response = ros.call(client, SetMagnetMode.Request(foot=MagnetState.REAR, mode=MagnetState.TOUCHED))
    assert response.success, response.message
    assert response.state.foot == MagnetState.REAR
    assert response.state.mode == MagnetState.TOUCHED
    refused = ros.call(client, SetMagnetMode.Request(foot=MagnetState.FRONT, mode=MagnetState.FAULT))
    assert not refused.success
    assert "cannot be commanded" in refused.message


def test_action_round_trip_between_processes(ros, echo_server):
    from action_msgs.msg import GoalStatus
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg

    from ara_msgs.action import TrackPath

    client = ros.action_client(TrackPath, "track_path")
    feedback = []
    path = PathMsg()
    path.header.frame_id = "odom"
    for i in range(5):
        pose = PoseStamped()
        pose.pose.position.x = 0.1 * i
        path.poses.append(pose)
    accepted, result = ros.send_goal(
        client, TrackPath.Goal(path=path, speed=0.1), feedback_cb=lambda fb: feedback.append(fb.feedback)
    )
    assert accepted
    assert result.status == GoalStatus.STATUS_SUCCEEDED
    assert result.result.success
    assert "5 poses" in result.result.message
    assert feedback and feedback[-1].progress == pytest.approx(1.0)

    accepted, result = ros.send_goal(client, TrackPath.Goal(path=PathMsg(), speed=0.1))
    assert accepted
    assert result.status == GoalStatus.STATUS_ABORTED
    assert result.result.message == "empty path"


def test_harness_reports_a_node_that_dies(launch_node):
    with pytest.raises(NodeStartError, match="refusing to start on purpose"):
        launch_node(str(NODES / "crash_on_start.py"), name="crash_on_start", timeout=10)


def test_harness_stops_its_nodes(ros, launch_node):
    proc = launch_node(str(NODES / "echo_server.py"), name="echo_stop_check")
    assert proc.alive()
    code = proc.stop()
    assert not proc.alive()
    assert code is not None
    # Gone from the graph too (DDS announces the participant's departure).
    from ara_harness import wait_until

    wait_until(lambda: ("echo_stop_check", "/") not in ros.node.get_node_names_and_namespaces(), 10)


def test_environment_is_private():
    import os

    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert 1 <= int(os.environ["ROS_DOMAIN_ID"]) <= 101
    assert Path(os.environ["ROS_LOG_DIR"]).is_dir()
