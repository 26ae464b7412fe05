"""A fake robot in the test process: what mobile, inch-worm, magnet and perception would be.

Fake ``track_path`` / ``inchworm_jump`` action servers and a fake ``set_magnet_mode`` service,
plus a 20 Hz stream of ``magnet_state`` (both feet), ``odom`` and ``surface_assessment`` whose
content the test sets. Everything crosses DDS to the switching_controller in its own process.
"""

from __future__ import annotations

import math
import threading
import time

from ara_msgs.action import InchwormJump, TrackPath
from ara_msgs.msg import MagnetState, RobotMode, SurfaceAssessment
from ara_msgs.srv import SetMagnetMode
from nav_msgs.msg import Odometry
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.qos import DurabilityPolicy, QoSProfile


class FakeRobot:
    def __init__(self, ros, ns: str = "", *, magnets: bool = True, perception: bool = True) -> None:
        """``magnets=False``: no fake set_magnet_mode / magnet_state (a real arduino_bridge runs);
        ``perception=False``: no fake surface_assessment (a real surface_assessor runs)."""
        self.ros = ros
        node = ros.node
        p = (ns.rstrip("/") + "/") if ns else ""
        self.lock = threading.Lock()
        self.group = ReentrantCallbackGroup()
        self.assessment_mode: int | None = SurfaceAssessment.MOBILE if perception else None
        self.publish_magnets = magnets
        self.publish_odom = True
        self.feet = {
            MagnetState.FRONT: [MagnetState.UNTOUCHED, True, ""],
            MagnetState.REAR: [MagnetState.UNTOUCHED, True, ""],
        }
        self.refuse_release = False
        self.magnet_requests: list[tuple[int, int]] = []
        self.path_goals: list = []
        self.jump_goals: list = []
        self.path_outcome = threading.Event()  # set: the running path goal succeeds
        self.path_cancelled = threading.Event()
        self.jump_cancelled = threading.Event()
        self.jump_success = True
        self.jump_delay_s = 0.2
        self.approach_distance = 0.0  # [m] what the assessments carry
        self.standing_edge = math.nan  # [m]
        self.odom_x = 0.0  # [m] the base's position along odom x (heading +x)
        self.drive_paths = False  # True: a path goal moves odom_x to its end at 0.2 m/s, then succeeds
        self.pub_assess = node.create_publisher(SurfaceAssessment, p + "surface_assessment", 10)
        self.pub_magnet = node.create_publisher(MagnetState, p + "magnet_state", 10)
        self.pub_odom = node.create_publisher(Odometry, p + "odom", 10)
        latched = QoSProfile(depth=50, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.modes = ros.collector(RobotMode, p + "robot_mode", latched)
        self.path_server = ActionServer(
            node,
            TrackPath,
            p + "track_path",
            self._exec_path,
            goal_callback=lambda g: GoalResponse.ACCEPT,
            cancel_callback=lambda g: CancelResponse.ACCEPT,
            callback_group=self.group,
        )
        self.jump_server = ActionServer(
            node,
            InchwormJump,
            p + "inchworm_jump",
            self._exec_jump,
            goal_callback=lambda g: GoalResponse.ACCEPT,
            cancel_callback=lambda g: CancelResponse.ACCEPT,
            callback_group=self.group,
        )
        self.magnet_srv = None
        if magnets:
            self.magnet_srv = node.create_service(
                SetMagnetMode, p + "set_magnet_mode", self._on_magnet_cmd, callback_group=self.group
            )
        self.timer = node.create_timer(0.05, self._publish, callback_group=self.group)

    def close(self) -> None:
        self.path_outcome.set()
        # (through the client, which holds its executor meanwhile: see RosTestClient.destroy)
        self.ros.destroy(
            self.timer,
            self.path_server,
            self.jump_server,
            self.magnet_srv,
            self.pub_assess,
            self.pub_magnet,
            self.pub_odom,
            self.modes.subscription,
        )

    # -- streams -----------------------------------------------------------------------------
    def _publish(self) -> None:
        stamp = self.ros.node.get_clock().now().to_msg()
        with self.lock:
            mode = self.assessment_mode
            feet = {k: list(v) for k, v in self.feet.items()}
        if self.publish_magnets:
            for foot, (m, on, fault) in feet.items():
                msg = MagnetState()
                msg.header.stamp = stamp
                msg.foot = foot
                msg.mode = m
                msg.requested_mode = m
                msg.on_surface = on
                msg.fault = fault
                self.pub_magnet.publish(msg)
        if self.publish_odom:
            odom = Odometry()
            odom.header.stamp = stamp
            odom.header.frame_id = "odom"
            odom.pose.pose.orientation.w = 1.0
            odom.pose.pose.position.x = self.odom_x
            self.pub_odom.publish(odom)
        if mode is not None:
            a = SurfaceAssessment()
            a.header.stamp = stamp
            a.header.frame_id = "base_link"
            a.mode = mode
            a.switch_value = mode == SurfaceAssessment.MOBILE
            a.foot_pose_valid = mode == SurfaceAssessment.INCHWORM
            a.foot_pose.position.x = 0.35
            a.foot_pose.position.z = -0.07
            a.foot_pose.orientation.w = 1.0
            a.reason = "fake"
            a.approach_distance = self.approach_distance
            a.standing_edge_distance = self.standing_edge
            self.pub_assess.publish(a)

    # -- servers -----------------------------------------------------------------------------
    def _on_magnet_cmd(self, req, res):
        self.magnet_requests.append((req.foot, req.mode))
        with self.lock:
            if req.mode == MagnetState.UNTOUCHED and self.refuse_release:
                res.success = False
                res.message = "interlock: the partner foot is not on a surface"
            else:
                self.feet[req.foot][0] = req.mode
                res.success = True
                res.message = "reached"
            res.state.foot = req.foot
            res.state.mode = self.feet[req.foot][0]
        return res

    def _exec_path(self, goal_handle):
        self.path_goals.append(goal_handle.request)
        result = TrackPath.Result()
        end_x = goal_handle.request.path.poses[-1].pose.position.x if goal_handle.request.path.poses else 0.0
        while True:
            if self.drive_paths:
                self.odom_x = min(end_x, self.odom_x + 0.2 * 0.02)
                if self.odom_x >= end_x - 1e-9:
                    self.path_outcome.set()
            if goal_handle.is_cancel_requested:
                self.path_cancelled.set()
                goal_handle.canceled()
                result.message = "cancelled"
                return result
            if self.path_outcome.is_set():
                self.path_outcome.clear()
                result.success = True
                result.message = "path finished"
                goal_handle.succeed()
                return result
            time.sleep(0.02)

    def _exec_jump(self, goal_handle):
        self.jump_goals.append(goal_handle.request)
        result = InchwormJump.Result()
        deadline = time.monotonic() + self.jump_delay_s
        while time.monotonic() < deadline:
            if goal_handle.is_cancel_requested:
                self.jump_cancelled.set()
                goal_handle.canceled()
                result.message = "cancelled"
                return result
            time.sleep(0.02)
        if self.jump_success:
            with self.lock:
                for f in self.feet.values():
                    f[0] = MagnetState.TOUCHED
            result.success = True
            result.message = "jumped"
            goal_handle.succeed()
        else:
            result.success = False
            result.message = "no IK solution"
            goal_handle.abort()
        return result

    # -- helpers -----------------------------------------------------------------------------
    def states(self) -> list[str]:
        return [m.state_name for m in self.modes.messages]

    def wait_state(self, name: str, timeout: float = 10.0) -> RobotMode:
        try:
            return self.modes.wait_for(1, lambda m: m.state_name == name, timeout)[-1]
        except TimeoutError as exc:
            last = self.modes.messages[-1] if self.modes.messages else None
            why = f"; last: {last.event} ({last.reason})" if last is not None else ""
            raise TimeoutError(f"{exc}; states so far {self.states()}{why}") from None
