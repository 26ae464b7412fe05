"""The wheel plant of the mobile DDS tests, in its own process (as sim_world is in the demo), so a
stalled test process is not the robot's stall.

``python diff_drive_plant.py --ros-args -r __ns:=/NS -p output:=odom|wheels -p seed:=N ...``

- sub ``cmd_vel`` (geometry_msgs/Twist): the wheel command.
- ``output: wheels``: pub ``wheel_joint_states`` (the four wheel angles by joint name) and ``imu``
  (gyro z), what ara_magnet's arduino_bridge publishes; every 20 ms period that has passed is
  simulated and published, stamped when it ended (a starved process sends its samples late, in a
  burst, with their own stamps, as a real sensor over a busy link), and the firmware's command
  watchdog (``watchdog_s``) stops the wheels when ``cmd_vel`` stops.
- ``output: odom``: pub ``odom`` (nav_msgs/Odometry, the true pose); a backlog over 0.1 s is
  dropped (the world pauses while the process is starved instead of driving the last command blind).
- pub ``plant_truth`` (nav_msgs/Odometry): the true pose every period, whatever ``output`` is.
- srv ``~/set_publishing`` (std_srvs/SetBool): stop / resume the ``odom`` or wheel stream (the
  plant keeps moving); the response's message is the plant's ``time.monotonic()`` at the switch
  (CLOCK_MONOTONIC: the same clock in every process of this machine).
"""

from __future__ import annotations

import math
import threading
import time

import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import SetBool

from ara_mobile.diff_drive_sim import DiffDriveSim, SimParams

PERIOD_S = 0.02
WHEEL_JOINTS = ["front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel"]


class Plant:
    def __init__(self, node) -> None:
        p = {
            name: node.declare_parameter(name, default).value
            for name, default in (
                ("output", "odom"),
                ("seed", 0),
                ("slip_mean", 0.0),
                ("slip_std", 0.0),
                ("lateral_creep_std", 0.0),
                ("watchdog_s", 0.0),
            )
        }
        if p["output"] not in ("odom", "wheels"):
            raise ValueError(f"output must be odom or wheels, got {p['output']!r}")
        self.node = node
        self.wheels = p["output"] == "wheels"
        self.watchdog_s = float(p["watchdog_s"])
        self.sim = DiffDriveSim(
            SimParams(
                slip_mean=float(p["slip_mean"]),
                slip_std=float(p["slip_std"]),
                lateral_creep_std=float(p["lateral_creep_std"]),
            ),
            seed=int(p["seed"]),
        )
        self.lock = threading.Lock()
        self.publishing = True
        self.last_cmd = time.monotonic()
        self.truth = node.create_publisher(Odometry, "plant_truth", 10)
        if self.wheels:
            self.js = node.create_publisher(JointState, "wheel_joint_states", 10)
            self.imu = node.create_publisher(Imu, "imu", 10)
        else:
            self.odom = node.create_publisher(Odometry, "odom", 10)
        node.create_subscription(Twist, "cmd_vel", self._on_cmd, 10)
        node.create_service(SetBool, "~/set_publishing", self._on_set_publishing)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _on_cmd(self, msg: Twist) -> None:
        with self.lock:
            self.sim.command_twist(msg.linear.x, msg.angular.z)
            self.last_cmd = time.monotonic()

    def _on_set_publishing(self, req, resp):
        self.publishing = bool(req.data)
        resp.success = True
        resp.message = repr(time.monotonic())
        return resp

    def _stamp(self, t_end: float) -> Time:
        late_ns = int((time.monotonic() - t_end) * 1e9)
        t_ns = self.node.get_clock().now().nanoseconds - late_ns
        return Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)

    def _pose_msg(self, x: float, y: float, yaw: float, stamp: Time) -> Odometry:
        m = Odometry()
        m.header.stamp = stamp
        m.header.frame_id = "odom"
        m.pose.pose.position.x, m.pose.pose.position.y = x, y
        m.pose.pose.orientation.z, m.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        return m

    def _period(self, t_end: float) -> None:
        with self.lock:
            if self.watchdog_s > 0 and t_end - self.last_cmd > self.watchdog_s:
                self.sim.command_twist(0.0, 0.0)
            self.sim.step(PERIOD_S)
            x, y, yaw = self.sim.pose
            left, right = self.sim.encoders()
            gyro = self.sim.gyro()
        stamp = self._stamp(t_end)
        self.truth.publish(self._pose_msg(x, y, yaw, stamp))
        if not self.publishing:
            return
        if not self.wheels:
            self.odom.publish(self._pose_msg(x, y, yaw, stamp))
            return
        g = Imu()
        g.header.stamp = stamp
        g.angular_velocity.z = gyro
        self.imu.publish(g)
        js = JointState()
        js.header.stamp = stamp
        js.name = list(WHEEL_JOINTS)
        js.position = [left, right, left, right]
        self.js.publish(js)

    def _run(self) -> None:
        nxt = time.monotonic()
        while not self._stop.is_set():
            if not self.wheels and time.monotonic() - nxt > 0.1:
                nxt = time.monotonic() - PERIOD_S  # odom plant: drop the backlog, pause the world
            while nxt + PERIOD_S <= time.monotonic():
                nxt += PERIOD_S
                self._period(nxt)
            time.sleep(max(0.0, nxt + PERIOD_S - time.monotonic()))

    def close(self) -> None:
        self._stop.set()
        self.thread.join(2)


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("diff_drive_plant")
    plant = Plant(node)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        plant.close()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
