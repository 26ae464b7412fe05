"""The mission demo's observer node (``ara-demo``): watches the mission over DDS (robot_mode,
assessments, magnets, odometry, ground truth, defects, overlays), calls the mission services and
sets parameters to inject faults; :func:`fetch_defect_map` reads the inspector's latched map.

rclpy is imported inside, so the demo's plain modules import this one without ROS.
"""

from __future__ import annotations

import queue
import threading
import time
from pathlib import Path

from ara_sim.demo_graph import SuiteNames, take_snapshot
from ara_sim.demo_process import log
from ara_sim.demo_report import MissionLog
from ara_sim.demo_setup import surface_of

STATE_NAMES = {0: "IDLE", 1: "MOBILE", 2: "ASSESS", 3: "INCHWORM", 4: "HOLD", 5: "DONE", 6: "APPROACH"}


class DemoNode:
    """The demo's own rclpy node: watches the mission, calls the mission services, injects faults."""

    def __init__(self, mission: MissionLog, world, out: Path, ignore_history: bool = False) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        from ara_msgs.msg import DefectSummary, MagnetState, RobotMode, SurfaceAssessment
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import Image, PointCloud2

        from rclpy.signals import SignalHandlerOptions

        self.rclpy = rclpy
        # the demo's own SIGINT handler only: rclpy's would shut the context down at Ctrl-C, before
        # the demo has paused the mission and read the feet
        rclpy.init(args=None, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("ara_demo")
        self.mission, self.world, self.out = mission, world, out
        self.lock = threading.Lock()
        self.phase_q: queue.Queue = queue.Queue()
        self.assessments: list = []  # (t, msg)
        self.magnets: dict[int, object] = {}
        self.magnet_history: list = []
        self.odom_xy: list[float] | None = None
        # attached: robot_mode's latched history is an earlier run's (read before restart() could
        # drop it, an old ASSESS would grab an old cloud)
        self.since_ns = self.node.get_clock().now().nanoseconds if ignore_history else 0
        self._closing = False
        self.decision_cloud = None  # a cloud seen in ASSESS: the view the decision is made on (Fig. 9)
        self.overlays: list = []  # (t, Image)
        best = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        latched = QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        n = self.node
        n.create_subscription(RobotMode, "robot_mode", self._on_mode, latched)
        n.create_subscription(SurfaceAssessment, "surface_assessment", self._on_assessment, best)
        n.create_subscription(MagnetState, "magnet_state", self._on_magnet, best)
        n.create_subscription(PoseStamped, "ground_truth_pose", self._on_pose, 10)
        n.create_subscription(Odometry, "odom", self._on_odom, best)
        n.create_subscription(DefectSummary, "defect_summary", self._on_defects, 10)
        n.create_subscription(Image, "defect_overlay", self._on_overlay, 2)
        self._PointCloud2 = PointCloud2
        self._cloud_sub = None  # subscribed only while grabbing one cloud: a second reader of the
        #                         large clouds all the time costs perception frames on a loaded CPU
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(n)
        self._spin = threading.Thread(target=self._run, daemon=True)
        self._spin.start()

    def _run(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass
        except Exception as exc:  # noqa: BLE001 (a spin error is a line, never a thread's traceback)
            if not self._closing:
                log(f"the demo node stopped spinning: {type(exc).__name__}: {exc}")

    # --- callbacks ----------------------------------------------------------------------------
    def restart(self) -> None:
        """Forget what was seen so far: robot_mode is latched with a history, so changes from
        before this moment (an earlier run on an attached suite) are ignored from now on."""
        self.since_ns = self.node.get_clock().now().nanoseconds
        with self.lock:
            self.mission.restart(time.monotonic())
            self.decision_cloud = None
            self.overlays = []
        while not self.phase_q.empty():
            self.phase_q.get_nowait()

    def _on_mode(self, msg) -> None:
        if msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec < self.since_ns:
            return
        with self.lock:
            ph = self.mission.on_mode(
                time.monotonic(),
                msg.state_name or STATE_NAMES.get(msg.state, "?"),
                STATE_NAMES.get(msg.previous_state, "?"),
                msg.event,
                msg.reason,
            )
            if ph is not None and ph.name == "ASSESS":
                self.grab_cloud()  # stopped at the edge: the view the switching decision is made on
        if ph is not None:
            self.phase_q.put((ph, msg.event, msg.reason))

    def _on_assessment(self, msg) -> None:
        with self.lock:
            self.assessments.append((time.monotonic(), msg))
            if len(self.assessments) > 400:
                del self.assessments[:100]

    def _on_magnet(self, msg) -> None:
        with self.lock:
            self.magnets[msg.foot] = msg
            self.magnet_history.append((time.monotonic(), msg.foot, msg.mode, msg.requested_mode, msg.on_surface))

    def _on_pose(self, msg) -> None:
        from ara_sim.geometry import make_transform, quat_to_matrix

        p, q = msg.pose.position, msg.pose.orientation
        T = make_transform(quat_to_matrix([q.x, q.y, q.z, q.w]), [p.x, p.y, p.z])
        with self.lock:
            self.mission.on_pose(time.monotonic(), (p.x, p.y, p.z), surface_of(self.world, T))

    def _on_odom(self, msg) -> None:
        self.odom_xy = [msg.pose.pose.position.x, msg.pose.pose.position.y]

    def _on_defects(self, msg) -> None:
        xy = None
        if msg.robot_pose_valid:
            xy = [msg.robot_pose.pose.position.x, msg.robot_pose.pose.position.y]
        with self.lock:
            self.mission.on_defects(time.monotonic(), msg.defect_fraction, [r.area_px for r in msg.regions], xy)

    def _on_overlay(self, msg) -> None:
        with self.lock:
            self.overlays.append((time.monotonic(), msg))
            if len(self.overlays) > 60:
                self.overlays = self.overlays[::2]  # keep a spread over the whole run

    def grab_cloud(self) -> None:
        """Keep the next cloud (the robot stands still in ASSESS), then unsubscribe."""
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        if self._cloud_sub is None:
            qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
            self._cloud_sub = self.node.create_subscription(self._PointCloud2, "points", self._on_points, qos)

    def _on_points(self, msg) -> None:
        self.decision_cloud = msg
        if self._cloud_sub is not None:
            self.node.destroy_subscription(self._cloud_sub)
            self._cloud_sub = None

    # --- calls ------------------------------------------------------------------------------
    def trigger(self, name: str, timeout: float = 10.0):
        from std_srvs.srv import Trigger

        cli = self.node.create_client(Trigger, name)
        try:
            if not cli.wait_for_service(timeout_sec=timeout):
                return None
            fut = cli.call_async(Trigger.Request())
            end = time.monotonic() + timeout
            while not fut.done() and time.monotonic() < end:
                time.sleep(0.02)
            return fut.result() if fut.done() else None
        finally:
            self.node.destroy_client(cli)

    def set_param(self, node: str, name: str, value: float, timeout: float = 10.0) -> str:
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters

        cli = self.node.create_client(SetParameters, f"{node}/set_parameters")
        try:
            if not cli.wait_for_service(timeout_sec=timeout):
                return f"{node}/set_parameters not available"
            req = SetParameters.Request(
                parameters=[
                    Parameter(
                        name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
                    )
                ]
            )
            fut = cli.call_async(req)
            end = time.monotonic() + timeout
            while not fut.done() and time.monotonic() < end:
                time.sleep(0.02)
            if not fut.done():
                return "no answer"
            r = fut.result().results[0]
            return "ok" if r.successful else f"refused: {r.reason}"
        finally:
            self.node.destroy_client(cli)

    def last_assessment(self) -> float | None:
        """When (monotonic) the newest surface_assessment arrived; None: never."""
        with self.lock:
            return self.assessments[-1][0] if self.assessments else None

    def graph(self, names: SuiteNames):
        return take_snapshot(self.node, names)

    def feet(self) -> dict:
        """foot -> (mode, on_surface) of the newest magnet_state per foot."""
        with self.lock:
            return {f: (m.mode, m.on_surface) for f, m in self.magnets.items()}

    def close(self) -> None:
        self._closing = True
        self.executor.shutdown(timeout_sec=2.0)
        self._spin.join(timeout=5.0)  # the node is destroyed only once nothing spins it
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def fetch_defect_map(node, timeout: float = 10.0, topic: str = "defect_map"):
    """The latest ``ara_msgs/DefectMap`` on the latched ``topic``, received with a spinning rclpy
    ``node`` (None when none arrives within ``timeout`` s)."""
    from ara_msgs.msg import DefectMap
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    got: list = []
    ev = threading.Event()

    def on_map(msg):
        got.append(msg)
        ev.set()

    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    sub = node.create_subscription(DefectMap, topic, on_map, qos)
    try:
        ev.wait(timeout)
    finally:
        node.destroy_subscription(sub)
    return got[-1] if got else None
