"""odometry: wheel joint states + IMU yaw rate (+ marker fixes) -> nav_msgs/Odometry ``odom``.

Subscribes ``wheel_joint_states`` (sensor_msgs/JointState from the arduino_bridge: wheel angles
[rad] by joint name; the side's angle is the mean of its ``left_joints`` / ``right_joints``),
``imu`` (sensor_msgs/Imu, angular_velocity.z [rad/s]) and ``marker_pose``
(geometry_msgs/PoseStamped of the base in the odom frame, from marker_localizer). Publishes
``odom`` on every wheel sample. Service ``reset_odometry`` (std_srvs/Trigger) restarts at the origin.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ara_common.params import ParamError, Spec
from ara_common.ros_node import declare, on_set, run_node
from ara_common.stamps import stamp_to_seconds
from ara_common.transforms import QuaternionError, yaw_from_quaternion, yaw_to_quaternion
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import Trigger

from ara_mobile.odometry import OdometryError, OdometryParams, WheelImuOdometry


@dataclass
class OdometryNodeParams:
    left_joints: list = field(default_factory=lambda: ["front_left_wheel", "rear_left_wheel"])
    right_joints: list = field(default_factory=lambda: ["front_right_wheel", "rear_right_wheel"])
    wheel_radius: float = 0.05
    track_width: float = 0.30
    gyro_weight: float = 1.0
    gyro_timeout: float = 0.1
    marker_gain: float = 0.5
    marker_gate: float = 0.25
    marker_yaw_gate: float = 0.5
    use_markers: bool = True
    odom_frame: str = "odom"
    base_frame: str = "base_link"


SPECS = {
    "left_joints": Spec("wheel joint names of the left side (their mean angle is the side's)", read_only=True),
    "right_joints": Spec("wheel joint names of the right side", read_only=True),
    "wheel_radius": Spec("[m] wheel radius", 0.005, 0.5),
    "track_width": Spec("[m] distance between the left and right wheel contact lines", 0.02, 2.0),
    "gyro_weight": Spec("[-] heading from the gyro (1) or the encoder differential (0)", 0.0, 1.0),
    "gyro_timeout": Spec("[s] older gyro samples are not used", 0.005, 2.0),
    "marker_gain": Spec("[-] fraction of a marker fix's innovation applied", 0.0, 1.0),
    "marker_gate": Spec("[m] marker fixes further than this from the estimate are refused", 0.005, 10.0),
    "marker_yaw_gate": Spec("[rad] heading innovation gate", 0.01, 3.1416),
    "use_markers": Spec("apply marker_pose corrections"),
    "odom_frame": Spec("frame of the published pose", read_only=True),
    "base_frame": Spec("child frame of the published odometry", read_only=True),
}


def _core_params(p: OdometryNodeParams) -> OdometryParams:
    op = OdometryParams(
        wheel_radius=p.wheel_radius,
        track_width=p.track_width,
        gyro_weight=p.gyro_weight,
        gyro_timeout=p.gyro_timeout,
        marker_gain=p.marker_gain,
        marker_gate=p.marker_gate,
        marker_yaw_gate=p.marker_yaw_gate,
    )
    op.validate()
    return op


class OdometryNode(Node):
    def __init__(self) -> None:
        super().__init__("odometry")
        self.params: OdometryNodeParams = declare(self, OdometryNodeParams, SPECS)
        if not self.params.left_joints or not self.params.right_joints:
            raise ParamError("left_joints and right_joints must name at least one joint each")
        try:
            self.odo = WheelImuOdometry(_core_params(self.params))
        except OdometryError as exc:
            raise ParamError(f"invalid parameters: {exc}") from exc
        self.odo.localized = False
        self.add_on_set_parameters_callback(on_set(self, OdometryNodeParams, SPECS, self._apply))
        sensor = QoSProfile(depth=20, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.pub = self.create_publisher(Odometry, "odom", 10)
        self.create_subscription(JointState, "wheel_joint_states", self._on_wheels, sensor)
        self.create_subscription(Imu, "imu", self._on_imu, sensor)
        self.create_subscription(PoseStamped, "marker_pose", self._on_marker, 10)
        self.create_service(Trigger, "reset_odometry", self._on_reset)
        self.get_logger().info(f"odometry: left {self.params.left_joints}, right {self.params.right_joints}")

    def _apply(self, candidate: OdometryNodeParams) -> None:
        try:
            self.odo.p = _core_params(candidate)
        except OdometryError as exc:
            raise ValueError(str(exc)) from exc

    def _now(self, stamp) -> float:
        t = stamp_to_seconds(stamp)
        return t if t > 0.0 else self.get_clock().now().nanoseconds * 1e-9

    def _on_imu(self, msg: Imu) -> None:
        if msg.angular_velocity_covariance[0] < 0.0:
            # REP-145: -1 marks the rate as invalid (the bridge's IMU fault); let the gyro time out
            # so the heading comes from the encoders until the IMU recovers
            self.get_logger().warning(
                "imu reports an invalid angular velocity: encoder heading", throttle_duration_sec=5.0
            )
            return
        try:
            self.odo.update_gyro(self._now(msg.header.stamp), msg.angular_velocity.z)
        except OdometryError as exc:
            self.get_logger().warning(f"imu sample ignored: {exc}", throttle_duration_sec=2.0)

    def _side_angle(self, msg: JointState, names: list) -> float | None:
        vals = []
        for n in names:
            try:
                i = msg.name.index(n)
            except ValueError:
                return None
            if i >= len(msg.position):
                return None
            vals.append(msg.position[i])
        return sum(vals) / len(vals)

    def _on_wheels(self, msg: JointState) -> None:
        left = self._side_angle(msg, self.params.left_joints)
        right = self._side_angle(msg, self.params.right_joints)
        if left is None or right is None:
            self.get_logger().warning(
                f"wheel_joint_states lacks the configured joints (got {list(msg.name)}, "
                f"want {self.params.left_joints} + {self.params.right_joints})",
                throttle_duration_sec=5.0,
            )
            return
        t = self._now(msg.header.stamp)
        gaps, last = self.odo.gaps, self.odo.stamp
        try:
            self.odo.update_wheels(t, left, right)
        except OdometryError as exc:
            self.get_logger().warning(
                f"wheel sample ignored: {exc} (left={left}, right={right}, t={t:.3f})", throttle_duration_sec=2.0
            )
            if "backwards" in str(exc):
                # a restarted bridge / replayed bag: restart integration from this sample
                x, y, yaw = self.odo.x, self.odo.y, self.odo.yaw
                localized = self.odo.localized
                self.odo.reset(x, y, yaw)
                self.odo.localized = localized
            return
        if self.odo.gaps > gaps:
            self.get_logger().warning(
                f"wheel samples {t - last:.2f} s apart: integrated with the encoder heading", throttle_duration_sec=5.0
            )
        self._publish(msg.header.stamp if stamp_to_seconds(msg.header.stamp) > 0 else self.get_clock().now().to_msg())

    def _on_marker(self, msg: PoseStamped) -> None:
        if not self.params.use_markers:
            return
        if msg.header.frame_id and msg.header.frame_id != self.params.odom_frame:
            self.get_logger().warning(
                f"marker_pose in frame {msg.header.frame_id!r} ignored (want {self.params.odom_frame!r})",
                throttle_duration_sec=5.0,
            )
            return
        try:
            yaw = yaw_from_quaternion(msg.pose.orientation)
        except QuaternionError as exc:
            self.get_logger().warning(f"marker fix ignored: {exc}", throttle_duration_sec=2.0)
            return
        try:
            res = self.odo.correct(self._now(msg.header.stamp), msg.pose.position.x, msg.pose.position.y, yaw)
        except OdometryError as exc:
            self.get_logger().warning(f"marker fix ignored: {exc}", throttle_duration_sec=2.0)
            return
        if not res.accepted:
            self.get_logger().warning(f"marker fix refused: {res.reason}", throttle_duration_sec=2.0)

    def _on_reset(self, request, response):
        self.odo.reset()
        self.odo.localized = False
        response.success = True
        response.message = "odometry reset to the origin"
        return response

    def _publish(self, stamp) -> None:
        o = self.odo
        msg = Odometry()
        msg.header.stamp = stamp
        msg.header.frame_id = self.params.odom_frame
        msg.child_frame_id = self.params.base_frame
        msg.pose.pose.position.x = o.x
        msg.pose.pose.position.y = o.y
        _, _, msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = yaw_to_quaternion(o.yaw)
        cov = [0.0] * 36
        cov[0] = cov[7] = o.var_xy + 1e-6
        cov[14] = cov[21] = cov[28] = 1e6  # z, roll, pitch: not estimated (planar odometry)
        cov[35] = o.var_yaw + 1e-6
        msg.pose.covariance = cov
        msg.twist.twist.linear.x = o.v
        msg.twist.twist.angular.z = o.omega
        tcov = [0.0] * 36
        tcov[0] = tcov[35] = 1e-4
        tcov[7] = tcov[14] = tcov[21] = tcov[28] = 1e6
        msg.twist.covariance = tcov
        self.pub.publish(msg)


def main(args=None) -> int:
    return run_node(OdometryNode, args=args, name="odometry")


if __name__ == "__main__":
    raise SystemExit(main())
