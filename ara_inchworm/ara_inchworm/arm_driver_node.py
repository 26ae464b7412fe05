"""arm_driver: executes trajectory_msgs/JointTrajectory on an arm backend and publishes joint_states.

Subscribes ``arm_trajectory`` (JointTrajectory; an empty one stops the arm where it is), publishes
``joint_states`` (sensor_msgs/JointState, at ``rate_hz``) and ``arm_status``
(diagnostic_msgs/DiagnosticStatus: OK 'executing'/'done'/'idle', ERROR 'rejected: <why>'; the key
``stamp`` carries the trajectory's header stamp so a client can match it).

Backends: ``sim`` (``SimulatedArm``: follows the commanded positions within the joint velocity
limits) and ``dynamixel`` (``DynamixelArm``: the servos on ``port`` through ROBOTIS's dynamixel_sdk;
``joint_states`` then carries the present velocities and, as ``effort``, the present currents [A]).
``sim_speed`` plays trajectories faster than the wall clock (tests and demos, with the simulated arm
or ``ara-fake-dynamixel --speed``); on the robot it stays 1.

A servo fault (missing servo, hardware error, position outside the limits, lost communication) stops
the running trajectory, holds the arm and is reported as ``arm_status`` ERROR ``fault: <why>`` with
the trajectory's stamp (the planner's action fails with it) and on ``diagnostics``
(diagnostic_msgs/DiagnosticArray, 1 Hz: connection, fault, per-servo hardware error and current).
Nothing moves again until a new trajectory arrives and the cause is gone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ara_common.params import Spec
from ara_common.ros_node import declare, on_set, run_node
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ara_inchworm.arm_backend import Limits, SimulatedArm, TrajectoryFollower, TrajectoryRejected, accept_trajectory
from ara_inchworm.configurations import MOBILE
from ara_inchworm.dynamixel_protocol import ProtocolError, load_model
from ara_inchworm.robot_model import JointLimitError, default_model

BACKENDS = ("sim", "dynamixel")
BAUDS = (57600, 115200, 1000000, 2000000, 3000000, 4000000)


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
    port: str = "/dev/ttyUSB0"
    baud: int = 1000000
    servo_model: str = "pro_plus"
    servo_ids: tuple = (1, 2, 3, 4, 5, 6)
    servo_directions: tuple = (1, 1, 1, 1, 1, 1)
    zero_offsets: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    comm_timeout_s: float = 0.5
    reconnect_interval_s: float = 0.5
    limit_margin: float = 0.02
    max_acceleration: float = 1.0

    def validate(self) -> ArmDriverParams:
        for name, lo, hi in (
            ("rate_hz", 1.0, 1000.0),
            ("sim_speed", 0.1, 50.0),
            ("goal_tolerance", 1e-4, 0.5),
            ("start_tolerance", 1e-4, 1.0),
            ("comm_timeout_s", 0.05, 10.0),
            ("reconnect_interval_s", 0.05, 10.0),
            ("limit_margin", 0.0, 0.2),
            ("max_acceleration", 0.05, 20.0),
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise ParamError(f"{name} must be in [{lo}, {hi}], got {v!r}")
        if self.backend not in BACKENDS:
            raise ParamError(f"backend must be one of {BACKENDS}, got {self.backend!r}")
        if len(self.initial_positions) != 6 or not all(math.isfinite(v) for v in self.initial_positions):
            raise ParamError(f"initial_positions must be 6 finite numbers, got {list(self.initial_positions)}")
        if self.baud not in BAUDS:
            raise ParamError(f"baud must be one of {BAUDS}, got {self.baud!r}")
        ids = list(self.servo_ids)
        if len(ids) != 6 or len(set(ids)) != 6 or not all(isinstance(i, int) and 0 <= i <= 252 for i in ids):
            raise ParamError(f"servo_ids must be 6 distinct ids in 0..252, got {ids}")
        if len(self.servo_directions) != 6 or any(d not in (1, -1) for d in self.servo_directions):
            raise ParamError(f"servo_directions must be 6 values of 1 or -1, got {list(self.servo_directions)}")
        if len(self.zero_offsets) != 6 or not all(
            math.isfinite(v) and abs(v) <= 2 * math.pi for v in self.zero_offsets
        ):
            raise ParamError(f"zero_offsets must be 6 finite angles within +-2 pi rad, got {list(self.zero_offsets)}")
        if not self.port:
            raise ParamError("port must name a serial device")
        return self


_DESCRIPTIONS = {
    "rate_hz": ("[Hz] control and joint_states rate (read-only)", (1.0, 1000.0)),
    "sim_speed": ("simulated time per wall-clock time (1 = real time)", (0.1, 50.0)),
    "goal_tolerance": ("[rad] a trajectory is done when every joint is this close to its end", (1e-4, 0.5)),
    "start_tolerance": ("[rad] a trajectory whose first point is farther from the arm is rejected", (1e-4, 1.0)),
    "backend": ("arm backend: 'sim' | 'dynamixel' (read-only)", None),
    "initial_positions": ("[rad] simulated start joints (URDF order, read-only)", None),
    "port": ("dynamixel: serial device of the servo bus (read-only)", None),
    "baud": ("dynamixel: [baud] bus rate (read-only)", None),
    "servo_model": ("dynamixel: control table, config/dynamixel_<model>.yaml (read-only)", None),
    "servo_ids": ("dynamixel: servo id per joint, URDF order (read-only)", None),
    "servo_directions": ("dynamixel: +1 / -1 per joint (read-only)", None),
    "zero_offsets": ("dynamixel: [rad] joint angle at servo tick 0, per joint (read-only)", None),
    "comm_timeout_s": ("dynamixel: [s] no valid status for longer = fault", (0.05, 10.0)),
    "reconnect_interval_s": ("dynamixel: [s] between tries to reopen a lost port", (0.05, 10.0)),
    "limit_margin": ("dynamixel: [rad] beyond the URDF limits = fault", (0.0, 0.2)),
    "max_acceleration": ("dynamixel: [rad/s^2] servo profile acceleration", (0.05, 20.0)),
}
_READ_ONLY = {
    "rate_hz",
    "backend",
    "initial_positions",
    "port",
    "baud",
    "servo_model",
    "servo_ids",
    "servo_directions",
    "zero_offsets",
}
SPECS = {
    name: Spec(text, *(rng or (None, None)), read_only=name in _READ_ONLY)
    for name, (text, rng) in _DESCRIPTIONS.items()
}


class ArmDriverNode(Node):
    def __init__(self, **kwargs):
        super().__init__("arm_driver", **kwargs)
        self.params: ArmDriverParams = declare(self, ArmDriverParams, SPECS, check=ArmDriverParams.validate)
        self.model = default_model()
        self.limits = Limits(self.model.joint_names, self.model.lower, self.model.upper, self.model.velocity)
        try:
            init = self.model.check_joints(self.params.initial_positions)
        except JointLimitError as exc:
            raise ParamError(f"initial_positions: {exc}") from exc
        self._fault_reported: str | None = None
        if self.params.backend == "dynamixel":
            self.backend = self._make_dynamixel()
        else:
            self.backend = SimulatedArm(
                self.model.joint_names, self.model.lower, self.model.upper, self.model.velocity, init
            )
        self.follower = TrajectoryFollower(self.backend, self.params.goal_tolerance)
        self._stamp = ""
        self.add_on_set_parameters_callback(on_set(self, ArmDriverParams, SPECS, self._apply))
        self.pub_js = self.create_publisher(JointState, "joint_states", 10)
        self.pub_status = self.create_publisher(DiagnosticStatus, "arm_status", 10)
        self.create_subscription(JointTrajectory, "arm_trajectory", self._on_trajectory, 10)
        self.pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self._last = self.get_clock().now()
        self.create_timer(1.0 / self.params.rate_hz, self._tick)
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(
            f"arm_driver ({self.params.backend}) at {self.params.rate_hz:.0f} Hz, sim_speed {self.params.sim_speed}"
        )

    def _make_dynamixel(self):
        from ara_inchworm.dynamixel_arm import DynamixelArm, ServoFault, ServoJoint

        p = self.params
        try:
            servo = load_model(p.servo_model)
        except ProtocolError as exc:
            raise ParamError(f"servo_model: {exc}") from exc
        joints = [
            ServoJoint(n, int(i), int(d), float(o))
            for n, i, d, o in zip(self.model.joint_names, p.servo_ids, p.servo_directions, p.zero_offsets)
        ]
        arm = DynamixelArm(
            joints,
            servo,
            p.port,
            p.baud,
            self.model.lower,
            self.model.upper,
            self.model.velocity,
            max_acceleration=p.max_acceleration,
            comm_timeout=p.comm_timeout_s,
            limit_margin=p.limit_margin,
            reconnect_interval=p.reconnect_interval_s,
        )
        try:
            arm.connect()
            self.get_logger().info(
                f"servos {list(p.servo_ids)} ({servo.name}) on {p.port}: torque on at "
                f"{[round(float(v), 4) for v in arm.read()]}"
            )
        except ServoFault as exc:
            arm.fault = str(exc)  # retried every reconnect_interval_s; a goal re-arms once it is back
            self.get_logger().error(f"servo bus not ready: {exc}")
        return arm

    def _apply(self, new: ArmDriverParams) -> None:
        """Take an accepted update into the follower and the backend (ParamError refuses it)."""
        new.validate()
        self.follower.tolerance = new.goal_tolerance
        if hasattr(self.backend, "comm_timeout"):
            self.backend.comm_timeout = new.comm_timeout_s
            self.backend.reconnect_interval = new.reconnect_interval_s
            self.backend.limit_margin = new.limit_margin
            self.backend.amax = new.max_acceleration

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
        if hasattr(self.backend, "rearm"):
            from ara_inchworm.dynamixel_arm import ServoFault

            try:
                self.backend.rearm()  # a latched fault clears only for a new goal, once its cause is gone
                self.backend.set_profile(self.model.velocity * 1.05, self.params.max_acceleration)
            except ServoFault as exc:
                self.get_logger().error(f"rejected trajectory: servo fault: {exc}")
                self._status(DiagnosticStatus.ERROR, f"rejected: servo fault: {exc}")
                return
            except OSError as exc:
                self.get_logger().error(f"rejected trajectory: servo bus: {exc}")
                self._status(DiagnosticStatus.ERROR, f"rejected: servo bus: {exc}")
                return
            self._fault_reported = None
        try:
            traj = accept_trajectory(
                msg.joint_names,
                [list(p.positions) for p in msg.points],
                [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points],
                self.limits,
                current=self.backend.read(),
                start_tolerance=self.params.start_tolerance,
            )
        except (TrajectoryRejected, ValueError) as exc:
            self.get_logger().error(
                f"rejected trajectory ({len(msg.points)} points, joints {list(msg.joint_names)}): {exc}"
            )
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
        fault = getattr(self.backend, "fault", None)
        if fault is not None and fault != self._fault_reported:
            # the backend holds and ignores commands; drop the trajectory so that it never resumes
            was_running = self.follower.active
            self.follower.trajectory = None
            self._fault_reported = fault
            self.get_logger().error(f"servo fault{' during a trajectory' if was_running else ''}: {fault}; holding")
            self._status(DiagnosticStatus.ERROR, f"fault: {fault}")
        js = JointState()
        js.header.stamp = now.to_msg()
        js.name = list(self.model.joint_names)
        js.position = [float(v) for v in self.backend.read()]
        if hasattr(self.backend, "velocity") and hasattr(self.backend, "current"):
            js.velocity = [float(v) for v in self.backend.velocity]
            js.effort = [float(v) for v in self.backend.current]  # [A] present current
        self.pub_js.publish(js)

    def _publish_diagnostics(self) -> None:
        b = self.backend
        fault = getattr(b, "fault", None)
        st = DiagnosticStatus(
            name="arm_driver: servos" if hasattr(b, "joints") else "arm_driver: sim",
            hardware_id=self.params.backend,
            level=DiagnosticStatus.ERROR if fault else DiagnosticStatus.OK,
            message=f"fault: {fault}" if fault else "ok",
        )
        values = [KeyValue(key="fault", value=fault or "")]
        if hasattr(b, "joints"):
            for key in ("connected", "port_name", "reads", "failed_reads", "reconnects"):
                values.append(KeyValue(key=key, value=str(getattr(b, key))))
            for j, e, c in zip(b.joints, b.hardware_error, b.current):
                values.append(
                    KeyValue(
                        key=f"id {j.dxl_id} {j.name}", value=f"hardware_error 0x{int(e):02x}, current {float(c):.3f} A"
                    )
                )
        st.values = values
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.pub_diag.publish(arr)


def main(args=None) -> int:
    return run_node(ArmDriverNode, args=args, name="arm_driver", config_errors=(ParamError,))


if __name__ == "__main__":
    raise SystemExit(main())
