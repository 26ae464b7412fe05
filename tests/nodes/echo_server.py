"""A stand-in node for the harness tests: a SetMagnetMode service and a TrackPath action server.

The service answers with the state "reached" (mode echoed); the action server sends one feedback
per path pose and succeeds, or aborts a path with no poses. Run it as a process:
``python tests/nodes/echo_server.py --ros-args -r __node:=echo_server``.
"""

from __future__ import annotations

import sys
import time

from ara_common.ros_node import run_node
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node

from ara_msgs.action import TrackPath
from ara_msgs.msg import MagnetState
from ara_msgs.srv import SetMagnetMode


class EchoServer(Node):
    def __init__(self) -> None:
        super().__init__("echo_server")
        group = ReentrantCallbackGroup()
        self.create_service(SetMagnetMode, "set_magnet_mode", self._on_set_mode, callback_group=group)
        self._action = ActionServer(
            self,
            TrackPath,
            "track_path",
            self._execute,
            callback_group=group,
            cancel_callback=lambda _goal: CancelResponse.ACCEPT,
        )

    def _on_set_mode(self, request: SetMagnetMode.Request, response: SetMagnetMode.Response):
        if request.mode not in (MagnetState.UNTOUCHED, MagnetState.TOUCHED):
            response.success = False
            response.message = f"mode {request.mode} cannot be commanded"
            return response
        response.success = True
        response.message = "reached"
        response.state.foot = request.foot
        response.state.mode = request.mode
        response.state.requested_mode = request.mode
        response.state.setpoint_mm = 0.0 if request.mode == MagnetState.TOUCHED else 1.0
        response.state.on_surface = True
        response.state.header.stamp = self.get_clock().now().to_msg()
        return response

    def _execute(self, goal_handle):
        poses = goal_handle.request.path.poses
        result = TrackPath.Result()
        if not poses:
            goal_handle.abort()
            result.message = "empty path"
            return result
        for i, _pose in enumerate(poses):
            if goal_handle.is_cancel_requested:
                goal_handle.canceled()
                result.message = "cancelled"
                return result
            feedback = TrackPath.Feedback(cross_track_error=0.001 * i, progress=(i + 1) / len(poses))
            goal_handle.publish_feedback(feedback)
            time.sleep(0.02)
        goal_handle.succeed()
        result.success = True
        result.message = f"tracked {len(poses)} poses at {goal_handle.request.speed:.2f} m/s"
        result.final_error = 0.0
        return result


def main(args=None) -> int:
    return run_node(EchoServer, args=args, name="echo_server", num_threads=4)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
