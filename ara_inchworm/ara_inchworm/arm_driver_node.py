"""arm_driver: executes trajectory_msgs/JointTrajectory on an arm backend and publishes joint_states.

Subscribes ``arm_trajectory`` (JointTrajectory; an empty one stops the arm where it is), publishes
``joint_states`` (sensor_msgs/JointState, at ``rate_hz``) and ``arm_status``
(diagnostic_msgs/DiagnosticStatus: OK 'executing'/'done'/'idle', ERROR 'rejected: <why>'; the key
``stamp`` carries the trajectory's header stamp so a client can match it).

The backend is ``SimulatedArm`` (``backend: sim``): it follows the commanded positions within the
joint velocity limits. ``sim_speed`` runs the simulated world faster than the wall clock (tests and
demos); a Dynamixel backend would implement ``ArmBackend`` (ticks = rad * 500000 / pi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ara_inchworm.arm_backend import Limits, SimulatedArm, TrajectoryFollower, TrajectoryRejected, accept_trajectory
from ara_inchworm.configurations import MOBILE
from ara_inchworm.robot_model import JointLimitError, default_model


class ParamError(ValueError):
    """A parameter value is out of range."""


@dataclass
class ArmDriverParams:
    rate_hz: float = 50.0
    sim_speed: float = 1.0
    goal_tolerance: float = 0.01
    start_tolerance: float = 0.05
    backend: str = "sim"
    initial_positions: tuple = MOBILE

    def validate(self) -> ArmDriverParams:
        for name, lo, hi in (("rate_hz", 1.0, 1000.0), ("sim_speed", 0.1, 50.0), ("goal_tolerance", 1e-4, 0.5),
                             ("start_tolerance", 1e-4, 1.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise ParamError(f"{name} must be in [{lo}, {hi}], got {v!r}")
        if self.backend != "sim":
            raise ParamError(f"backend {self.backend!r} not available here (only 'sim'; a Dynamixel backend "
                             "implements ara_inchworm.arm_backend.ArmBackend)")
        if len(self.initial_positions) != 6 or not all(math.isfinite(v) for v in self.initial_positions):
            raise ParamError(f"initial_positions must be 6 finite numbers, got {list(self.initial_positions)}")
        return self


_DESCRIPTIONS = {
    "rate_hz": ("[Hz] control and joint_states rate (read-only)", (1.0, 1000.0)),
    "sim_speed": ("simulated time per wall-clock time (1 = real time)", (0.1, 50.0)),
    "goal_tolerance": ("[rad] a trajectory is done when every joint is this close to its end", (1e-4, 0.5)),
    "start_tolerance": ("[rad] a trajectory whose first point is farther from the arm is rejected", (1e-4, 1.0)),
    "backend": ("arm backend: 'sim' (read-only)", None),
    "initial_positions": ("[rad] simulated start joints (URDF order, read-only)", None),
}
_READ_ONLY = {"rate_hz", "backend", "initial_positions"}


class ArmDriverNode(Node):
    def __init__(self, **kwargs):
        super().__init__("arm_driver", **kwargs)
        defaults = ArmDriverParams()
        for f in fields(ArmDriverParams):
            desc, rng = _DESCRIPTIONS[f.name]
            d = ParameterDescriptor(description=desc, read_only=f.name in _READ_ONLY)
            if rng is not None:
                d.floating_point_range = [FloatingPointRange(from_value=rng[0], to_value=rng[1])]
            value = getattr(defaults, f.name)
            self.declare_parameter(f.name, list(value) if isinstance(value, tuple) else value, d)
        self.params = self._read_params()
        self.model = default_model()
        self.limits = Limits(self.model.joint_names, self.model.lower, self.model.upper, self.model.velocity)
        try:
            init = self.model.check_joints(self.params.initial_positions)
        except JointLimitError as exc:
            raise ParamError(f"initial_positions: {exc}") from exc
        self.backend = SimulatedArm(self.model.joint_names, self.model.lower, self.model.upper, self.model.velocity,
                                    init)
        self.follower = TrajectoryFollower(self.backend, self.params.goal_tolerance)
        self._stamp = ""
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.pub_js = self.create_publisher(JointState, "joint_states", 10)
        self.pub_status = self.create_publisher(DiagnosticStatus, "arm_status", 10)
        self.create_subscription(JointTrajectory, "arm_trajectory", self._on_trajectory, 10)
        self._last = self.get_clock().now()
        self.create_timer(1.0 / self.params.rate_hz, self._tick)
        self.get_logger().info(f"arm_driver ({self.params.backend}) at {self.params.rate_hz:.0f} Hz, "
                               f"sim_speed {self.params.sim_speed}")

    def _read_params(self) -> ArmDriverParams:
        vals = {}
        for f in fields(ArmDriverParams):
            v = self.get_parameter(f.name).value
            vals[f.name] = tuple(v) if f.name == "initial_positions" else v
        return ArmDriverParams(**vals).validate()

    def _on_set_parameters(self, params) -> SetParametersResult:
        cur = {f.name: getattr(self.params, f.name) for f in fields(ArmDriverParams)}
        for p in params:
            if p.name in cur:
                cur[p.name] = tuple(p.value) if p.name == "initial_positions" else p.value
        try:
            new = ArmDriverParams(**cur).validate()
        except (ParamError, TypeError) as exc:
            self.get_logger().warning(f"refused parameter update: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self.params = new
        self.follower.tolerance = new.goal_tolerance
        return SetParametersResult(successful=True)

    def _status(self, level, message: str) -> None:
        st = DiagnosticStatus(level=level, name="arm_driver", message=message, hardware_id=self.params.backend)
        st.values = [KeyValue(key="stamp", value=self._stamp)]
        self.pub_status.publish(st)

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        self._stamp = f"{msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}"
        if not msg.points:
            self.follower.stop()
            self._status(DiagnosticStatus.OK, "stopped")
            return
        try:
            traj = accept_trajectory(
                msg.joint_names, [list(p.positions) for p in msg.points],
                [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points], self.limits,
                current=self.backend.read(), start_tolerance=self.params.start_tolerance)
        except (TrajectoryRejected, ValueError) as exc:
            self.get_logger().error(f"rejected trajectory ({len(msg.points)} points, joints {list(msg.joint_names)}):"
                                    f" {exc}")
            self._status(DiagnosticStatus.ERROR, f"rejected: {exc}")
            return
        self.follower.start(traj)
        self._status(DiagnosticStatus.OK, "executing")
        self.get_logger().info(f"executing {len(traj.times)} points, {traj.duration:.2f} s")

    def _tick(self) -> None:
        now = self.get_clock().now()
        dt = (now - self._last).nanoseconds * 1e-9
        self._last = now
        dt = min(max(dt, 0.0), 0.2) * self.params.sim_speed  # a stalled timer must not teleport the arm
        if self.follower.update(dt):
            self._status(DiagnosticStatus.OK, "done")
        js = JointState()
        js.header.stamp = now.to_msg()
        js.name = list(self.model.joint_names)
        js.position = [float(v) for v in self.backend.read()]
        self.pub_js.publish(js)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = ArmDriverNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParamError as exc:
        print(f"arm_driver: bad parameters: {exc}", flush=True)
        raise SystemExit(2) from exc
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
