"""``ara-demo``: the paper's autonomous cycle in simulation, every node its own process.

    ara-demo [--world two_slabs|step_down|ibeam|PATH] [--out demo_output] [--timeout S]
             [--drive-on M] [--fault stale_clouds|link_drop|refuse_release] [--fault-after S]
             [--domain N] [--start-timeout S]

Starts ``ara-bringup --sim`` (sim_world, the fake Arduino on a pty, the bridge, perception,
odometry, marker localizer, tracker, arm driver, jump planner, inspector, switching controller),
records a bag with ``ara-record``, starts the mission (``start_mission``) once perception streams,
prints one line per phase as the controller changes state, and stops when the cycle completed
in the world (a jump done, the base on the new surface, driven on), the robot went to HOLD, or
the time ran out. Then it writes ``OUT/report.json``, the figures and prints the summary.

The suite runs on loopback-only discovery in a free private ROS domain (``ara_sim.ros_domain``;
``--domain N`` or ``ROS_DOMAIN_ID`` to choose one), and the demo watches the graph for a second
instance of the suite's nodes, servers or publishers (``ara_sim.demo_graph``): cross-talk stops
the run in HOLD. Every ending (never started, time limit, a node died, Ctrl-C, cross-talk, an
error) writes ``report.json`` with ``success: false``, the ``ending`` and the ``stop_reason``
(``ara_sim.demo_verdict``).

Exit code 0 only when the mission succeeded (with ``--fault``: when it ended in HOLD with both
feet held, the expected safe outcome), 1 otherwise, 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import queue
import re
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np

from ara_sim.demo_control import hold_and_record_feet, start_when_ready, wait_feet_held, wait_for_suite
from ara_sim.demo_graph import GraphGuard, GraphWatch, SuiteNames, take_snapshot
from ara_sim.demo_process import Process, lock_output, log, read_up_lines
from ara_sim.demo_report import MissionLog
from ara_sim.demo_verdict import RunEnded, conclude, held_as_expected, write_final_report  # noqa: F401
from ara_sim.ros_domain import DomainError, choose_domain
from ara_sim.world import WorldError, load_world, resolve_world

FAULTS = ("stale_clouds", "link_drop", "refuse_release")
RECORD_TOPICS = ("robot_mode", "surface_assessment", "magnet_state", "odom", "ground_truth_pose", "cmd_vel",
                 "wheel_joint_states", "defect_summary", "marker_pose", "camera_info", "joint_states",
                 "diagnostics")
GRAPH_CHECK_S = 1.0  # [s] between two graph checks (cross-talk, lost nodes)
# While the arm jumps nothing needs the camera (the controller ignores assessments mid-jump), but
# the planner's IK and search budgets are wall-clock seconds: on a shared CPU the renderer,
# perception and the inspector's network would eat them. These run nicer during INCHWORM.
YIELD_DURING_JUMP = ("ara_sim/sim_world", "ara_perception/surface_assessor", "ara_inspection/inspector",
                     "ara_mobile/marker_localizer")
STATE_NAMES = {0: "IDLE", 1: "MOBILE", 2: "ASSESS", 3: "INCHWORM", 4: "HOLD", 5: "DONE", 6: "APPROACH"}


def surface_of(world, T: np.ndarray, tol: float = 0.02, max_tilt_deg: float = 20.0) -> str | None:
    """The surface the base stands on: its plane within ``tol`` and its normal along base z."""
    best, best_h = None, tol
    for s in world.surfaces:
        h = abs(float((T[:3, 3] - s.origin) @ s.normal))
        if h <= best_h and float(T[:3, 2] @ s.normal) >= math.cos(math.radians(max_tilt_deg)):
            best, best_h = s.name, h
    return best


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
            ph = self.mission.on_mode(time.monotonic(), msg.state_name or STATE_NAMES.get(msg.state, "?"),
                                      STATE_NAMES.get(msg.previous_state, "?"), msg.event, msg.reason)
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
            req = SetParameters.Request(parameters=[Parameter(name=name, value=ParameterValue(
                type=ParameterType.PARAMETER_DOUBLE, double_value=float(value)))])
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


# ---------------------------------------------------------------------------------------------
def write_params_dir(out: Path, world_path: Path, world, markers: bool = True) -> Path:
    """Per-run overrides for ara-bringup --params: the world, and its ArUco markers for the
    marker localizer (odom frame = the start pose; ``markers`` False: an id the world lacks, so no
    corrections), with the camera extrinsic the sim config gives."""
    import yaml

    from ara_sim.geometry import matrix_to_quat

    d = out / "params"
    d.mkdir(parents=True, exist_ok=True)
    world_yaml = {"sim_world": {"ros__parameters": {"world_file": str(world_path)}}}
    (d / "sim_world.yaml").write_text(yaml.safe_dump(world_yaml))
    sim_cfg = Path(__file__).resolve().parents[2] / "ara_bringup" / "config" / "sim" / "sim_world.yaml"
    cam = {}
    if sim_cfg.is_file():
        cam = (yaml.safe_load(sim_cfg.read_text())["sim_world"]["ros__parameters"].get("camera_to_base") or {})
    # The marker map in the localizer's odom frame (= base_link at the start pose: T_start^-1
    # T_world_marker), x y z qx qy qz qw. The conventions agree as they are (checked end to end
    # on rendered frames by test/test_marker_fix_on_sim.py): ara_sim's marker frame is OpenCV's
    # (origin at the centre, x right, y up the marker image, z out of the surface), as are the
    # localizer's corners (ArUco order), and ``size`` is the black square's side (the quiet zone
    # is extra), which is what ``marker_length`` means. The 22 deg the corrected odometry once
    # steered the base off its lane came from the localizer's 6-DOF fixes of the mission camera's
    # small markers at 320 x 240 (up to 3 cm and 3 deg off, and the tracker chases a point 3 cm
    # ahead), since fixed in ara_mobile (planar solve, contour corners: within 1 mm / 0.1 deg at
    # 640 x 480, 6 mm / 0.5 deg at 320 x 240).
    # The localizer takes one marker_length and dictionary: markers of another kind than the
    # most common are left out.
    prm: dict = {}
    kinds = [(float(m.size), m.dictionary) for m in world.markers]
    if markers and kinds:
        kind = max(set(kinds), key=kinds.count)
        T_start_inv = np.linalg.inv(world.T_world_start)
        ids, poses = [], []
        for m in world.markers:
            if (float(m.size), m.dictionary) != kind:
                log(f"marker {m.id} ({m.size} m, {m.dictionary}) left out of the localizer's map "
                    f"(one size and dictionary: {kind[0]} m, {kind[1]})")
                continue
            T = T_start_inv @ m.T_world_marker
            ids.append(int(m.id))
            poses += [float(v) for v in T[:3, 3]] + [float(v) for v in matrix_to_quat(T[:3, :3])]
        prm.update({"marker_ids": ids, "marker_poses": poses, "marker_length": kind[0], "dictionary": kind[1]})
    else:
        # No corrections (--no-markers, or a world without markers): an id the world does not
        # have (the localizer's default map, id 0 at the origin, would misplace a world's id 0).
        prm.update({"marker_ids": [49], "marker_poses": [0.0, 0.0, -10.0, 0.0, 0.0, 0.0, 1.0]})
    if cam:
        prm["camera_to_base"] = cam
    if prm:
        (d / "marker_localizer.yaml").write_text(yaml.safe_dump({"marker_localizer": {"ros__parameters": prm}}))
    return d


def figures(out: Path, world, mission: MissionLog, node: DemoNode | None) -> list[str]:
    """The PNG figures: trajectory on the structure, the assessment view, inspection overlays."""
    made: list[str] = []
    from ara_sim.plot import plot_world

    traj = np.array([p[1:] for p in mission.trajectory]) if mission.trajectory else None
    verdict = "success" if mission.succeeded() else "failed"
    made.append(str(plot_world(world, out / "trajectory.png", traj,
                               title=f"'{world.name}': base trajectory ({verdict})")))
    if node is None:
        return made
    cloud = node.decision_cloud
    if cloud is not None:
        made += assessment_figure(out / "assessment.png", cloud)
    with node.lock:
        overlays = list(node.overlays)
    if overlays:
        made += overlay_figure(out / "inspection_overlays.png", overlays, mission.t0)
    # The inspector's merged defect map: defect_map.png, defects.geojson/.csv, the report's "defects".
    from ara_inspection.defect_figure import demo_defect_outputs

    files, node.defect_map = demo_defect_outputs(out, world, fetch_defect_map(node.node), traj)
    return made + files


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


def assessment_figure(path: Path, cloud) -> list[str]:
    """The paper's Fig. 9 view of the deciding cloud: plane inliers, boundary points (Algorithm 1),
    candidate rectangles and the chosen foot, by perception's own ``assess`` and plot helper with
    the parameters the node ran with (package file + sim override)."""
    from ara_perception.assessment import assess
    from ara_perception.cli import plot
    from ara_perception.cloud_io import cloud_from_msg
    from ara_perception.params import load_yaml

    root = Path(__file__).resolve().parents[2]
    p = None
    for f in (root / "ara_perception" / "config" / "surface_assessor.yaml",
              root / "ara_bringup" / "config" / "surface_assessor.yaml",
              root / "ara_bringup" / "config" / "sim" / "surface_assessor.yaml"):
        if f.is_file():
            p = load_yaml(f, p)
    pts = np.asarray(cloud_from_msg(cloud).points, dtype=np.float64).reshape(-1, 3)
    a = assess(pts, p, compute_boundary=True)
    plot(a, str(path))
    return [str(path)]


def overlay_figure(path: Path, overlays: list, t0: float) -> list[str]:
    """Up to six of the inspector's defect overlays over the run, in a grid with their times."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pick = [overlays[int(i)] for i in np.linspace(0, len(overlays) - 1, min(6, len(overlays)))]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (t, img) in zip(axes.ravel(), pick):
        ch = 3 if img.encoding in ("rgb8", "bgr8") else 1
        a = np.frombuffer(bytes(img.data), np.uint8).reshape(img.height, img.step)[:, : img.width * ch]
        a = a.reshape(img.height, img.width, ch) if ch == 3 else a.reshape(img.height, img.width)
        if img.encoding == "bgr8":
            a = a[..., ::-1]
        ax.imshow(a, cmap=None if ch == 3 else "gray")
        ax.set_title(f"t = {t - t0:.1f} s", fontsize=9)
    fig.suptitle("inspector: corrosion overlays (defect_overlay)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return [str(path)]


# ---------------------------------------------------------------------------------------------
def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="ara-demo", description=__doc__.split("\n\n")[0])
    ap.add_argument("--world", default="two_slabs", help="two_slabs | step_down | ibeam | a world YAML path")
    ap.add_argument("--out", default="demo_output", help="output folder (report.json, bag, figures, logs)")
    ap.add_argument("--timeout", type=float, default=150.0, help="mission time limit [s] after start_mission")
    ap.add_argument("--drive-on", type=float, default=0.10, help="[m] driven on the new surface = success")
    ap.add_argument("--fault", choices=FAULTS, help="inject a fault (see README): the run must end in HOLD")
    ap.add_argument("--fault-after", type=float, default=2.0,
                    help="[s] after entering the fault's phase (MOBILE; INCHWORM for link_drop)")
    ap.add_argument("--no-bag", action="store_true", help="do not record a bag")
    ap.add_argument("--no-markers", dest="markers", action="store_false",
                    help="no ArUco marker corrections: the marker localizer gets an id the world lacks "
                         "(default: the world's markers, in the odom frame of the start pose)")
    ap.add_argument("--attach", action="store_true",
                    help="use a suite already started with ara-bringup --sim (tests: one bringup, many runs); "
                         "the mission is reset first (abort_mission, reset_base)")
    ap.add_argument("--bringup-log", metavar="PATH",
                    help="with --attach: ara-bringup's output, for the nodes' pids (faults, priorities)")
    ap.add_argument("--domain", type=int, default=None, metavar="N",
                    help="ROS domain of the suite (default: ROS_DOMAIN_ID if set, else a free private domain); "
                         "discovery is on loopback only either way")
    ap.add_argument("--start-timeout", type=float, default=60.0, metavar="S",
                    help="[s] the mission must have started this long after the suite is up")
    ap.add_argument("--start-x", type=float, default=None,
                    help="[m] start this far along the world's start heading (a shortened mission): the "
                         "world is copied into OUT with the moved start")
    return ap.parse_args(argv)


def shortened_world(src: Path, out: Path, start_x: float) -> Path:
    """A copy of the world file with the robot's start moved ``start_x`` along its heading."""
    import yaml

    doc = yaml.safe_load(Path(src).read_text())
    robot = doc.get("robot") or {}
    pos = np.asarray(robot.get("position", [0.0, 0.0, 0.0]), dtype=float)
    head = np.asarray(robot.get("heading", [1.0, 0.0, 0.0]), dtype=float)
    robot["position"] = [float(v) for v in pos + start_x * head / np.linalg.norm(head)]
    doc["robot"] = robot
    doc["name"] = f"{doc.get('name', 'world')}_from_{start_x:.2f}"
    path = out / "world.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def start_suite(args, out: Path, params: Path, pids: dict, stopping: threading.Event,
                names: list | None = None) -> Process | None:
    """``ara-bringup --sim`` with the run's parameters, on this process's domain; the process once
    all nodes are up (their pids and graph names in ``pids``, ``names``), else None."""
    bindir = Path(sys.executable).parent
    log("starting ara-bringup --sim (one process per node) ...")
    bringup = Process("bringup", [str(bindir / "ara-bringup"), "--sim", "--params", str(params),
                                  "--log-dir", str(out / "logs"), "--start-timeout", "60",
                                  "--domain", os.environ["ROS_DOMAIN_ID"]],
                      out / "bringup.log")
    while not stopping.is_set():
        try:
            line = bringup.lines.get(timeout=0.5)
        except queue.Empty:
            if not bringup.alive():
                return bringup
            continue
        read_up_lines([line], pids, names if names is not None else [])
        if re.search(r"\] (up|skip|FAILED|died)", line):
            log(line.split("] ", 1)[-1])
        if "all " in line and " up" in line:
            return bringup
    return bringup


def reset_mission(node: DemoNode, timeout: float = 20.0) -> str:
    """On an attached suite: abort (-> IDLE, magnets held), restore the camera, base to the start."""
    r = node.trigger("abort_mission", timeout=10)
    cam = node.set_param("sim_world", "camera.rate_hz", 5.0)
    b = node.trigger("reset_base", timeout=10)
    end = time.monotonic() + timeout
    while time.monotonic() < end and not wait_feet_held(node, 0.5):
        pass
    return (f"abort: {r.message if r else 'no answer'}; camera: {cam}; "
            f"reset_base: {b.message if b else 'no answer'}")


def run(argv=None) -> int:
    args = parse_args(argv)
    out = Path(args.out)
    try:
        world_path = resolve_world(args.world)
        out.mkdir(parents=True, exist_ok=True)
        if args.start_x is not None:
            world_path = shortened_world(world_path, out, args.start_x)
        world = load_world(world_path)
        domain = choose_domain(args.domain)
    except (WorldError, DomainError, OSError, ValueError) as exc:
        print(f"ara-demo: {exc}", file=sys.stderr)
        return 2
    if args.attach and domain.source == "free":
        print("ara-demo: --attach needs the suite's domain: --domain N or ROS_DOMAIN_ID (ara-bringup prints it)",
              file=sys.stderr)
        return 2
    out_lock = lock_output(out)
    if out_lock is None:
        print(f"ara-demo: {out}/ is in use by another ara-demo run: pass another --out", file=sys.stderr)
        return 2
    os.environ.update(domain.env())  # this process (before rclpy) and every process it starts
    for old in ("report.json", "trajectory.png", "assessment.png", "inspection_overlays.png", "defect_map.png",
                "defects.geojson", "defects.csv"):
        (out / old).unlink(missing_ok=True)
    bindir = Path(sys.executable).parent
    params = write_params_dir(out, world_path, world, markers=args.markers)
    t_start = time.monotonic()
    mission = MissionLog(t0=t_start, drive_on_m=args.drive_on)
    stopping = threading.Event()

    def on_signal(signum, frame):  # noqa: ARG001
        stopping.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    log(f"world '{world.name}' ({world_path}); output in {out}/")
    log(domain.describe())
    pids: dict[str, int] = {}
    names: list[str] = []
    if args.bringup_log:
        try:
            read_up_lines(Path(args.bringup_log).read_text().splitlines(), pids, names)
        except (OSError, UnicodeDecodeError) as exc:
            print(f"ara-demo: --bringup-log: {exc}", file=sys.stderr)
            return 2
    bringup = None
    recorder = None
    node = None
    ending, verdict = "not_started", "not started"
    extra: dict = {"world": world.name, "ros_domain": domain.domain, "ros_domain_source": domain.source}
    mission_t0 = time.monotonic()
    try:
        if not args.attach:
            bringup = start_suite(args, out, params, pids, stopping, names)
            if stopping.is_set():
                raise RunEnded("interrupted", "interrupted while the suite came up")
            if bringup is None or not bringup.alive():
                raise RunEnded("not_started", "ara-bringup did not bring the suite up (see bringup.log and logs/)")
            extra["startup_s"] = round(time.monotonic() - t_start, 1)
            log(f"suite up in {extra['startup_s']} s")
        node = DemoNode(mission, world, out, ignore_history=args.attach)
        watch = GraphWatch(SuiteNames(own=tuple(names)))
        guard = GraphGuard(watch, lambda: node.graph(watch.names), None if bringup is None else bringup.alive,
                           GRAPH_CHECK_S)
        if args.attach:
            wait_for_suite(node, guard, args.start_timeout, stopping)
            log(f"attached; reset: {reset_mission(node)}")
            node.restart()
        if not args.no_bag:
            bag = out / "bag"
            if bag.exists():
                import shutil

                shutil.rmtree(bag)
            recorder = Process("record", [str(bindir / "ara-record"), str(bag), "--topics", *RECORD_TOPICS],
                               out / "record.log")
        ending, verdict, mission_t0 = run_mission(args, node, mission, guard, pids, stopping, extra)
    except RunEnded as end:
        ending, verdict = end.ending, end.reason
    except Exception as exc:  # noqa: BLE001 (whatever went wrong, the run still ends with its report)
        import traceback

        ending, verdict = "error", f"{type(exc).__name__}: {exc}"
        (out / "error.log").write_text(traceback.format_exc())
        log(f"ERROR {verdict} (traceback in {out / 'error.log'})")
    finally:
        if node is not None and "feet_at_end" not in extra:  # the run ended before or outside run_mission
            try:
                hold_and_record_feet(node, mission, extra)
            except Exception as exc:  # noqa: BLE001 (the report comes first)
                log(f"could not pause the mission / read the feet: {exc}")
        t_end = time.monotonic()
        extra["mission_s"] = round(t_end - mission_t0, 1)
        if ending == "not_started" and stopping.is_set():
            ending, verdict = "interrupted", f"interrupted (Ctrl-C) before the mission started: {verdict}"
        with node.lock if node is not None else contextlib.nullcontext():
            concl = conclude(mission, ending, verdict, t_end, fault=args.fault, expect=world.expect,
                             expect_why=world.expect_why, **extra)
        concl.doc.pop("refuse_toggled", None)
        concl.doc.update({"total_s": round(time.monotonic() - t_start, 1), "figures": [],
                          "bag": None if args.no_bag else str(out / "bag")})
        err = write_final_report(out / "report.json", concl)  # now: whatever the clean-up below does
        made: list[str] = []
        try:
            if recorder is not None:
                recorder.stop()
            made = figures(out, world, mission, node)
            dm = getattr(node, "defect_map", None) or {}
            if dm:  # the merged defects replace the per-frame fractions ("defect_map": counts, areas, frames)
                concl.doc["defect_map"] = {k: v for k, v in dm.items() if k != "defects"}
                if dm.get("available"):
                    concl.doc["defects"] = dm["defects"]
        except (ValueError, RuntimeError, OSError) as exc:
            log(f"figure failed: {exc}")
        if node is not None:
            if args.fault == "refuse_release" and "refuse_toggled" in extra:
                os.kill(extra["refuse_toggled"], signal.SIGUSR2)  # accept that foot's commands again
            if args.fault == "stale_clouds":
                node.set_param("sim_world", "camera.rate_hz", 5.0)
            node.close()
        if bringup is not None:
            log("stopping the suite ...")
            bringup.stop(timeout=30)
    concl.doc.update({"total_s": round(time.monotonic() - t_start, 1), "figures": made})
    err = write_final_report(out / "report.json", concl) or err
    success = concl.success and err is None
    print(mission.summary(success, concl.why), flush=True)
    if "defect_map" in concl.doc:
        from ara_inspection.defect_figure import defect_lines

        print("\n".join(defect_lines({**concl.doc["defect_map"], "defects": concl.doc["defects"]})), flush=True)
    log(f"{'SUCCESS' if success else 'FAILED'} ({ending}): {verdict}; report {out / 'report.json'}; "
        f"total {concl.doc['total_s']} s")
    return 0 if success else 1


def run_mission(args, node: DemoNode, mission: MissionLog, guard: GraphGuard, pids: dict,
                stopping: threading.Event, extra: dict) -> tuple[str, str, float]:
    """Start the mission and watch it until success, HOLD, DONE, cross-talk, a dead suite, Ctrl-C or
    the time limit; returns (ending, reason, mission start). The robot is left in HOLD (or as the
    controller left it: IDLE, DONE), the feet recorded in ``extra``."""
    msg = start_when_ready(args, node, guard, stopping)
    mission_t0 = time.monotonic()
    log(f"mission started: {msg}")
    ending, verdict = "", ""
    entered: dict[str, float] = {}
    fault_done = False
    while not stopping.is_set():
        try:
            ph, event, reason = node.phase_q.get(timeout=0.2)
            entered[ph.name] = time.monotonic()
            log(f"phase {ph.name:9s} at {ph.start_s:6.1f} s  <- {event}: {reason}")
        except queue.Empty:
            pass
        now = time.monotonic()
        try:
            guard.check(now)
        except RunEnded as end:
            ending, verdict = end.ending, end.reason
            log(f"STOP {verdict}")
            break
        if ph_changed := entered.get("_last") != mission.state:
            entered["_last"] = mission.state
        if ph_changed:
            jumping = mission.state == "INCHWORM"
            for key in YIELD_DURING_JUMP:
                # the inspector's network (a full core) always yields: inspection is never urgent
                prio = 10 if jumping or key == "ara_inspection/inspector" else 0
                if key in pids:
                    try:
                        os.setpriority(os.PRIO_PGRP, pids[key], prio)  # the node's process group
                    except OSError:
                        pass  # not permitted / gone: only the timing suffers
        if args.fault and not fault_done:
            fault_done = inject(args, node, mission, entered, pids, now, extra)
        with node.lock:
            state = mission.state
            ok = mission.succeeded()
        if ok:
            ending, verdict = "success", (f"cycle completed: jump done, on '{mission.current_surface()}', driven "
                                          f"{mission.driven_since_jump():.2f} m on it")
            break
        if state == "HOLD" and (not args.fault or fault_done):
            # HOLD is final without an operator; the magnets settle to TOUCHED (the link may be back first)
            wait_feet_held(node, 10.0)
            ending = "hold"
            verdict = f"HOLD: {mission.decisions[-1].reason if mission.decisions else mission.phases[-1].result}"
            break
        if state == "DONE":
            ending, verdict = "done", "coverage path finished" + ("" if mission.jumps_done else " without a jump")
            break
        if now - mission_t0 > args.timeout:
            ending, verdict = "time_limit", f"time limit {args.timeout:.0f} s reached in {state}"
            break
    if stopping.is_set() and ending not in ("success", "hold", "done"):
        ending, verdict = "interrupted", f"interrupted (Ctrl-C) in {mission.state}"
    hold_and_record_feet(node, mission, extra)
    return ending, verdict, mission_t0


def inject(args, node: DemoNode, mission: MissionLog, entered: dict, pids: dict, now: float,
           extra: dict) -> bool:
    """Inject ``args.fault`` once its phase has lasted ``args.fault_after``; True once done.

    - ``stale_clouds`` (MOBILE): sim_world's camera slows to one frame in 5 s (a real parameter
      update): clouds keep coming but too rarely to drive on.
    - ``link_drop`` (INCHWORM): the fake Arduino drops its pty (SIGUSR1: the port vanishes, the bridge's
      reads fail) for 2 s, mid-jump.
    - ``refuse_release`` (INCHWORM, once the rear foot is confirmed TOUCHED by the jump's first
      step): the firmware refuses every command of the rear foot (SIGUSR2), so the follow step's
      release of the rear foot is refused.
    """
    phase = "MOBILE" if args.fault == "stale_clouds" else "INCHWORM"
    if phase not in entered or now - entered[phase] < args.fault_after:
        return False
    pid = pids.get("ara_magnet/ara-fake-arduino")
    if args.fault == "stale_clouds":
        r = node.set_param("sim_world", "camera.rate_hz", 0.2)
        what = f"stale clouds: sim_world camera.rate_hz -> 0.2 Hz ({r})"
    elif pid is None:
        what = f"{args.fault}: no fake Arduino pid (ara-bringup output or --fake-arduino-pid)"
    elif args.fault == "link_drop":
        os.kill(pid, signal.SIGUSR1)
        what = f"serial link dropped for 2 s: fake Arduino pid {pid} (SIGUSR1) during {mission.state}"
    else:
        feet = node.feet()
        if feet.get(1, (0, False))[0] != 1:
            return False  # wait until the jump has touched the rear (standing) foot
        os.kill(pid, signal.SIGUSR2)
        extra["refuse_toggled"] = pid
        what = f"firmware refuses the rear foot's magnet commands (SIGUSR2 to pid {pid}) during {mission.state}"
    mission.faults.append(f"{mission.rel(now):.1f} s: {what}")
    log(f"FAULT {what}")
    return True


def main(argv=None) -> None:
    """``ara-demo``: :func:`run`, then leave with its exit code without the interpreter's teardown.

    Everything (report, figures, bag, summary) is written and the suite stopped when :func:`run`
    returns; rclpy's C++ side could still abort in the teardown that follows ("terminate called
    without an active exception", exit status -6 instead of the verdict's 0 or 1).
    """
    code = run(argv)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    main()
