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
import os
import queue
import re
import signal
import sys
import threading
import time
from pathlib import Path

from ara_common.share import use_suite_dds_profile
from ara_sim.demo_control import hold_and_record_feet, start_when_ready, wait_feet_held, wait_for_suite
from ara_sim.demo_figures import figures
from ara_sim.demo_graph import GraphGuard, GraphWatch, SuiteNames
from ara_sim.demo_node import DemoNode
from ara_sim.demo_process import Process, lock_output, log, read_up_lines
from ara_sim.demo_report import MissionLog
from ara_sim.demo_setup import shortened_world, write_params_dir
from ara_sim.demo_verdict import RunEnded, conclude, held_as_expected, write_final_report  # noqa: F401
from ara_sim.ros_domain import DomainError, choose_domain
from ara_sim.world import WorldError, load_world, resolve_world

FAULTS = ("stale_clouds", "link_drop", "refuse_release")
RECORD_TOPICS = (
    "robot_mode",
    "surface_assessment",
    "magnet_state",
    "odom",
    "ground_truth_pose",
    "cmd_vel",
    "wheel_joint_states",
    "defect_summary",
    "marker_pose",
    "camera_info",
    "joint_states",
    "diagnostics",
)
GRAPH_CHECK_S = 1.0  # [s] between two graph checks (cross-talk, lost nodes)
# While the arm jumps nothing needs the camera (the controller ignores assessments mid-jump), but
# the planner's IK and search budgets are wall-clock seconds: on a shared CPU the renderer,
# perception and the inspector's network would eat them. These run nicer during INCHWORM.
YIELD_DURING_JUMP = (
    "ara_sim/sim_world",
    "ara_perception/surface_assessor",
    "ara_inspection/inspector",
    "ara_mobile/marker_localizer",
)


# ---------------------------------------------------------------------------------------------
def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="ara-demo", description=__doc__.split("\n\n")[0])
    ap.add_argument("--world", default="two_slabs", help="two_slabs | step_down | ibeam | a world YAML path")
    ap.add_argument("--out", default="demo_output", help="output folder (report.json, bag, figures, logs)")
    ap.add_argument("--timeout", type=float, default=150.0, help="mission time limit [s] after start_mission")
    ap.add_argument("--drive-on", type=float, default=0.10, help="[m] driven on the new surface = success")
    ap.add_argument("--fault", choices=FAULTS, help="inject a fault (see README): the run must end in HOLD")
    ap.add_argument(
        "--fault-after",
        type=float,
        default=2.0,
        help="[s] after entering the fault's phase (MOBILE; INCHWORM for link_drop)",
    )
    ap.add_argument("--no-bag", action="store_true", help="do not record a bag")
    ap.add_argument(
        "--no-markers",
        dest="markers",
        action="store_false",
        help="no ArUco marker corrections: the marker localizer gets an id the world lacks "
        "(default: the world's markers, in the odom frame of the start pose)",
    )
    ap.add_argument(
        "--attach",
        action="store_true",
        help="use a suite already started with ara-bringup --sim (tests: one bringup, many runs); "
        "the mission is reset first (abort_mission, reset_base)",
    )
    ap.add_argument(
        "--bringup-log",
        metavar="PATH",
        help="with --attach: ara-bringup's output, for the nodes' pids (faults, priorities)",
    )
    ap.add_argument(
        "--domain",
        type=int,
        default=None,
        metavar="N",
        help="ROS domain of the suite (default: ROS_DOMAIN_ID if set, else a free private domain); "
        "discovery is on loopback only either way",
    )
    ap.add_argument(
        "--start-timeout",
        type=float,
        default=60.0,
        metavar="S",
        help="[s] the mission must have started this long after the suite is up",
    )
    ap.add_argument(
        "--start-x",
        type=float,
        default=None,
        help="[m] start this far along the world's start heading (a shortened mission): the "
        "world is copied into OUT with the moved start",
    )
    return ap.parse_args(argv)


def start_suite(
    args, out: Path, params: Path, pids: dict, stopping: threading.Event, names: list | None = None
) -> Process | None:
    """``ara-bringup --sim`` with the run's parameters, on this process's domain; the process once
    all nodes are up (their pids and graph names in ``pids``, ``names``), else None."""
    bindir = Path(sys.executable).parent
    log("starting ara-bringup --sim (one process per node) ...")
    bringup = Process(
        "bringup",
        [
            str(bindir / "ara-bringup"),
            "--sim",
            "--params",
            str(params),
            "--log-dir",
            str(out / "logs"),
            "--start-timeout",
            "60",
            "--domain",
            os.environ["ROS_DOMAIN_ID"],
        ],
        out / "bringup.log",
    )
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
    return f"abort: {r.message if r else 'no answer'}; camera: {cam}; reset_base: {b.message if b else 'no answer'}"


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
        print(
            "ara-demo: --attach needs the suite's domain: --domain N or ROS_DOMAIN_ID (ara-bringup prints it)",
            file=sys.stderr,
        )
        return 2
    out_lock = lock_output(out)
    if out_lock is None:
        print(f"ara-demo: {out}/ is in use by another ara-demo run: pass another --out", file=sys.stderr)
        return 2
    os.environ.update(domain.env())  # this process (before rclpy) and every process it starts
    use_suite_dds_profile()  # likewise: clouds in one shared-memory piece (else most are lost)
    for old in (
        "report.json",
        "trajectory.png",
        "assessment.png",
        "inspection_overlays.png",
        "defect_map.png",
        "defects.geojson",
        "defects.csv",
    ):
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
        guard = GraphGuard(
            watch, lambda: node.graph(watch.names), None if bringup is None else bringup.alive, GRAPH_CHECK_S
        )
        if args.attach:
            wait_for_suite(node, guard, args.start_timeout, stopping)
            log(f"attached; reset: {reset_mission(node)}")
            node.restart()
        if not args.no_bag:
            bag = out / "bag"
            if bag.exists():
                import shutil

                shutil.rmtree(bag)
            recorder = Process(
                "record", [str(bindir / "ara-record"), str(bag), "--topics", *RECORD_TOPICS], out / "record.log"
            )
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
            concl = conclude(
                mission,
                ending,
                verdict,
                t_end,
                fault=args.fault,
                expect=world.expect,
                expect_why=world.expect_why,
                **extra,
            )
        concl.doc.pop("refuse_toggled", None)
        concl.doc.update(
            {
                "total_s": round(time.monotonic() - t_start, 1),
                "figures": [],
                "bag": None if args.no_bag else str(out / "bag"),
            }
        )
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
    log(
        f"{'SUCCESS' if success else 'FAILED'} ({ending}): {verdict}; report {out / 'report.json'}; "
        f"total {concl.doc['total_s']} s"
    )
    return 0 if success else 1


def run_mission(
    args, node: DemoNode, mission: MissionLog, guard: GraphGuard, pids: dict, stopping: threading.Event, extra: dict
) -> tuple[str, str, float]:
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
            ending, verdict = (
                "success",
                (
                    f"cycle completed: jump done, on '{mission.current_surface()}', driven "
                    f"{mission.driven_since_jump():.2f} m on it"
                ),
            )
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


def inject(args, node: DemoNode, mission: MissionLog, entered: dict, pids: dict, now: float, extra: dict) -> bool:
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
