"""Run control through the demo's observer node (no rclpy: the node is passed in): waiting for
the suite, the start gate that says why the mission has not started, and the safe stop (pause into
HOLD, feet held) however a run ends."""

from __future__ import annotations

import os
import threading
import time

from ara_sim.demo_graph import GraphGuard
from ara_sim.demo_process import log
from ara_sim.demo_report import MissionLog
from ara_sim.demo_start import StartReporter, not_started_reason
from ara_sim.demo_verdict import RunEnded

FRESH_PERCEPTION_S = 3.0  # [s] an assessment newer than this: ask the controller to start


def wait_for_suite(node, guard: GraphGuard, timeout: float, stopping: threading.Event) -> None:
    """Attached: the suite's controller is in the graph, and the graph checks after it showed up
    (``confirm`` of them: discovery of a foreign node takes as long) found it alone."""
    end = time.monotonic() + timeout
    up_at = None
    while up_at is None or guard.checks - up_at < guard.watch.confirm:
        if up_at is None and guard.controller_up():
            up_at = guard.checks
        if stopping.is_set():
            raise RunEnded("interrupted", "interrupted while waiting for the suite")
        if time.monotonic() > end:
            raise RunEnded(
                "not_started",
                f"no suite on ROS domain {os.environ.get('ROS_DOMAIN_ID')}: "
                f"switching_controller not in the graph within {timeout:.0f} s",
            )
        guard.check(time.monotonic())
        time.sleep(0.1)


def start_when_ready(args, node, guard: GraphGuard, stopping: threading.Event) -> str:
    """Call start_mission once perception streams; until it is accepted, say why not (a line per
    change). Returns the controller's answer; raises RunEnded when the run ends first."""
    reporter = StartReporter()
    end = time.monotonic() + args.start_timeout
    refused = None
    while True:
        if stopping.is_set():
            raise RunEnded(
                "interrupted",
                "interrupted before the mission started" + (f" ({reporter.last})" if reporter.last else ""),
            )
        now = time.monotonic()
        guard.check(now)
        reason = not_started_reason(now, node.last_assessment(), FRESH_PERCEPTION_S, guard.controller_up())
        if reason is None:
            guard.check(now, force=True)  # the graph as it is now: clean, and watched long enough
            if guard.watch.pending:
                reason = f"checking the ROS graph: {guard.watch.pending[0]}"
            elif guard.checks < guard.watch.confirm:
                reason = "checking the ROS graph"
        if reason is None:
            res = node.trigger("start_mission", timeout=5)
            if res is not None and res.success:
                return res.message
            if res is not None and "cannot start" not in res.message:
                raise RunEnded("not_started", f"start_mission refused: {res.message}")
            refused = res.message if res is not None else "no answer from start_mission"
            reason = not_started_reason(
                time.monotonic(), node.last_assessment(), FRESH_PERCEPTION_S, guard.controller_up(), refused
            )
        line = reporter.update(now, reason)
        if line:
            log(line)
        if time.monotonic() > end:
            raise RunEnded(
                "not_started", f"the mission did not start within {args.start_timeout:.0f} s: {reporter.last or reason}"
            )
        time.sleep(0.5)


def hold_and_record_feet(node, mission: MissionLog, extra: dict) -> None:
    """Stop the robot safely before the suite stops: an active mission is paused (HOLD: wheels
    stopped, magnets held), then the feet are recorded in ``extra``."""
    if mission.state in ("MOBILE", "ASSESS", "INCHWORM", "APPROACH"):
        r = node.trigger("pause_mission", timeout=5)
        extra["paused"] = r.message if r is not None else "pause_mission: no answer"
        end = time.monotonic() + 5.0
        while time.monotonic() < end and mission.state != "HOLD":
            time.sleep(0.05)  # the HOLD is the report's last phase, not a change after the stop
        wait_feet_held(node, 10.0)
    feet = node.feet()
    names = {0: "UNTOUCHED", 1: "TOUCHED"}
    extra["feet_at_end"] = {
        ("front" if f == 0 else "rear"): {"mode": names.get(md, md), "on_surface": bool(on)}
        for f, (md, on) in feet.items()
    }
    extra["both_feet_held"] = len(feet) == 2 and all(md == 1 for md, _ in feet.values())
    extra["state_at_end"] = mission.state or None


def wait_feet_held(node, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        f = node.feet()
        if len(f) == 2 and all(md == 1 for md, _ in f.values()):
            return True
        time.sleep(0.1)
    return False
