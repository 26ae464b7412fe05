"""The mobile chain over DDS, three processes: plant (this test) -> wheel_joint_states + imu ->
odometry -> odom -> mobile_tracker -> cmd_vel -> plant."""

import math
import threading
import time
from pathlib import Path as FsPath

from action_msgs.msg import GoalStatus
from builtin_interfaces.msg import Time
from ara_msgs.action import TrackPath
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from sensor_msgs.msg import Imu, JointState

from ara_harness import wait_until
from ara_mobile.diff_drive_sim import DiffDriveSim, SimParams

CONFIG = FsPath(__file__).resolve().parents[1] / "config"
NS = "/mobile_chain_test"


class WheelPlant:
    """Sim publishing what the arduino_bridge publishes (wheel angles by joint name, gyro)."""

    def __init__(self, ros):
        # the config's geometry (0.05 m wheels, 0.30 m track); 1 % slip the odometry cannot see
        self.sim = DiffDriveSim(SimParams(slip_mean=0.01, slip_std=0.005, lateral_creep_std=0.0005), seed=4)
        self.ros = ros
        self.lock = threading.Lock()
        self.js = ros.publisher(JointState, f"{NS}/wheel_joint_states")
        self.imu = ros.publisher(Imu, f"{NS}/imu")
        self.sub = ros.node.create_subscription(Twist, f"{NS}/cmd_vel", self._on_cmd, 10)
        self._stop = threading.Event()
        self.last_cmd = time.monotonic()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    # the firmware's command watchdog (ara_magnet): wheels stop when cmd_vel stops this long
    WATCHDOG_S = 0.5
    PERIOD_S = 0.02

    def _on_cmd(self, msg):
        with self.lock:
            self.sim.command_twist(msg.linear.x, msg.angular.z)
            self.last_cmd = time.monotonic()

    def _run(self):
        # Real time, as the robot's: every 20 ms period that has passed is simulated and published,
        # stamped when it ended. When this process is starved the samples of the stall come late, in
        # a burst, with their own stamps (as a real sensor's over a busy link), and the wheels keep
        # the last command until the watchdog stops them (as the firmware's). (Pausing the world
        # instead, and stamping the next sample "now", gave the odometry a long interval with one
        # period's gyro rate: tens of cm of error.)
        nxt = time.monotonic()
        while not self._stop.is_set():
            while nxt + self.PERIOD_S <= time.monotonic():
                nxt += self.PERIOD_S
                with self.lock:
                    if nxt - self.last_cmd > self.WATCHDOG_S:
                        self.sim.command_twist(0.0, 0.0)
                    self.sim.step(self.PERIOD_S)
                    left, right = self.sim.encoders()
                    gyro = self.sim.gyro()
                late_ns = int((time.monotonic() - nxt) * 1e9)
                t_ns = self.ros.node.get_clock().now().nanoseconds - late_ns
                stamp = Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)
                g = Imu()
                g.header.stamp = stamp
                g.angular_velocity.z = gyro
                self.imu.publish(g)
                js = JointState()
                js.header.stamp = stamp
                js.name = ["front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel"]
                js.position = [left, right, left, right]
                self.js.publish(js)
            time.sleep(max(0.0, nxt + self.PERIOD_S - time.monotonic()))

    def close(self):
        self._stop.set()
        self.thread.join(2)
        # the subscription stays: destroying entities while the harness's executor thread waits
        # on them races in rclpy (InvalidHandle in the spin thread); the module's node goes soon


def test_drive_an_l_path_through_odometry_and_tracker(ros, launch_node):
    launch_node("odometry", namespace=NS, params_file=CONFIG / "odometry.yaml")
    launch_node("mobile_tracker", namespace=NS, params_file=CONFIG / "mobile_tracker.yaml")
    odom = ros.collector(Odometry, f"{NS}/odom")
    plant = WheelPlant(ros)
    try:
        ros.wait_for_subscribers(plant.js)
        ros.wait_for_subscribers(plant.imu)
        odom.wait_for(timeout=10)
        client = ros.action_client(TrackPath, f"{NS}/track_path")
        # readiness: the tracker must receive the odometry (its discovery of the odometry node can
        # take seconds on a loaded machine); a 3 mm goal succeeds at once when it does, and is
        # aborted as "odometry stale" after 2 s when it does not yet
        probe = TrackPath.Goal()
        probe.path = PathMsg()
        probe.path.header.frame_id = "odom"
        for x in (0.0, 0.003):
            ps = PoseStamped()
            ps.pose.position.x = x
            probe.path.poses.append(ps)
        probe.speed = 0.1
        wait_until(lambda: ros.send_goal(client, probe, timeout=10)[1].result.success, 30, interval=0.0,
                   message="tracker receives odometry")
        goal = TrackPath.Goal()
        goal.path = PathMsg()
        goal.path.header.frame_id = "odom"
        for x, y in ((0.0, 0.0), (0.4, 0.0), (0.4, 0.25)):
            ps = PoseStamped()
            ps.pose.position.x, ps.pose.position.y = x, y
            goal.path.poses.append(ps)
        goal.speed = 0.2
        ok, res = ros.send_goal(client, goal, timeout=40)
        assert ok and res.status == GoalStatus.STATUS_SUCCEEDED, res.result.message
        # as the odometry sees it; three processes on a loaded 2-core machine add latency to the
        # loop: 0.15 s of it gives ~13 mm rms, 0.3 s ~37 mm (the tracker still arrives); the
        # simulator benchmarks give the tracker's own accuracy without latency: ~1 mm
        assert res.result.rms_cross_track_error < 0.04
        x, y, _ = plant.sim.pose
        # the truth: the gyro kept the heading; 1 % slip the odometry cannot see shortens each leg
        # a little (no marker fixes in this chain), the corner counts as reached 8 mm before it
        assert math.hypot(x - 0.4, y - 0.25) < 0.025
        assert abs(x - 0.4) < 0.02
    finally:
        plant.close()
