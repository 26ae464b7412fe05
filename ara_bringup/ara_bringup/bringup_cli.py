"""``ara-bringup``: the whole suite, one process per node (what ``ros2 launch`` does on a robot).

    ara-bringup [--sim] [--foxglove] [--fake-dynamixel] [--params DIR] [--namespace NS] [--respawn] [--only N ...]
                [--skip N ...] [--domain N]

Prints one line per node as it comes up (graph query), then watches them: Ctrl-C (or SIGTERM)
stops all cleanly; a node that dies stops all and its last log lines are printed, unless
``--respawn`` restarts it. A node whose name is already in the graph (another suite on this
domain) is not started: bringup stops with that reason.

With ``--sim`` the suite runs on loopback-only discovery in a free private ROS domain
(``ara_sim.ros_domain``: never another suite's, never a robot's on the network) unless
``--domain N`` or ``ROS_DOMAIN_ID`` names one; the domain is printed with the line that joins it.
Without ``--sim`` the ROS environment is the caller's (``--domain N`` sets ``ROS_DOMAIN_ID``).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path

from ara_bringup.plan import NODES, PlanError, build_plan
from ara_common.share import use_suite_dds_profile
from ara_bringup.supervisor import Supervisor, SupervisorError


class GraphProbe:
    """A bare rclpy node used only to read the ROS graph (it publishes nothing)."""

    def __init__(self) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.signals import SignalHandlerOptions

        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(
            f"ara_bringup_probe_{id(self) & 0xFFFF:x}", context=self.context, start_parameter_services=False
        )

    def is_up(self, name: str, namespace: str) -> bool:
        return (name, namespace) in self.node.get_node_names_and_namespaces()

    def close(self) -> None:
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="ara-bringup", description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim", action="store_true", help="start ara_sim's sim_world and the fake Arduino too")
    ap.add_argument(
        "--foxglove",
        action="store_true",
        help="also start the live view: a Foxglove WebSocket server (ws://127.0.0.1:8765)",
    )
    ap.add_argument(
        "--fake-dynamixel",
        action="store_true",
        help="run the arm on ara-fake-dynamixel (Protocol 2.0 servo bus on a pty) with the dynamixel "
        "backend instead of SimulatedArm",
    )
    ap.add_argument("--params", metavar="DIR", help="folder of <node>.yaml files overriding the defaults")
    ap.add_argument("--namespace", metavar="NS", default="/", help="run the whole suite under NS (e.g. /ara1)")
    ap.add_argument("--respawn", action="store_true", help="restart a node that dies instead of stopping all")
    ap.add_argument("--only", nargs="+", metavar="NODE", help="start only these nodes")
    ap.add_argument("--skip", nargs="+", metavar="NODE", help="do not start these nodes")
    ap.add_argument("--log-dir", metavar="DIR", help="node log files (default: a new temp folder)")
    ap.add_argument("--start-timeout", type=float, default=30.0, metavar="S", help="per node [s]")
    ap.add_argument(
        "--domain",
        type=int,
        metavar="N",
        help="ROS domain ID (default: ROS_DOMAIN_ID; with --sim, if unset: a free private domain)",
    )
    ap.add_argument("--list", action="store_true", help="print the node table and exit")
    return ap.parse_args(argv)


def choose_ros_domain(args):
    """Set this process's (and so every node's) ROS domain; the choice (None: the caller's)."""
    if not args.sim:
        if args.domain is not None:
            if not 0 <= args.domain <= 232:
                raise ValueError(f"domain {args.domain} is not a ROS domain ID (0..232)")
            os.environ["ROS_DOMAIN_ID"] = str(args.domain)
        return None
    from ara_sim.ros_domain import DomainError, choose_domain

    try:
        choice = choose_domain(args.domain)
    except DomainError as exc:
        raise ValueError(str(exc)) from exc
    os.environ.update(choice.env())  # before rclpy; the supervisor's children inherit it
    return choice  # (the lock, if one was taken, is held while bringup runs)


def main(argv=None) -> int:
    args = parse_args(argv)
    use_suite_dds_profile()  # before rclpy; every node inherits it (clouds in one shared-memory piece)
    if args.list:
        for s in NODES:
            print(f"{s.key:40s} node {s.name:22s} config {s.config or '-':28s} {s.mode}")
        return 0
    run_dir = Path(tempfile.mkdtemp(prefix="ara_bringup_"))
    try:
        plan = build_plan(
            sim=args.sim,
            params_dir=args.params,
            namespace=args.namespace,
            only=args.only,
            skip=args.skip,
            run_dir=run_dir,
            fake_dynamixel=args.fake_dynamixel,
            foxglove=args.foxglove,
        )
    except PlanError as exc:
        print(f"ara-bringup: {exc}", file=sys.stderr)
        return 2
    for spec, why in plan.skipped:
        print(f"[ara-bringup] skip     {spec.key:38s} {why}", flush=True)
    if not plan.launches:
        print("ara-bringup: nothing to start", file=sys.stderr)
        return 1

    try:
        domain = choose_ros_domain(args)
    except ValueError as exc:
        print(f"ara-bringup: {exc}", file=sys.stderr)
        return 2
    if domain is not None:
        print(f"[ara-bringup] {domain.describe()}", flush=True)
    stop = threading.Event()

    def on_signal(signum, frame):  # noqa: ARG001
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    log_dir = Path(args.log_dir) if args.log_dir else run_dir / "logs"
    print(f"[ara-bringup] logs in {log_dir}", flush=True)
    probe = GraphProbe()
    sup = Supervisor(
        plan.launches,
        log_dir,
        probe.is_up,
        out=lambda s: print(s, flush=True),
        respawn=args.respawn,
        start_timeout=args.start_timeout,
    )
    try:
        try:
            sup.start_all(stop.is_set)
        except SupervisorError as exc:
            print(f"[ara-bringup] FAILED   {exc}", flush=True)
            return 1
        print(f"[ara-bringup] all {len(plan.launches)} up; Ctrl-C stops", flush=True)
        while not stop.is_set():
            if not sup.check(stop.is_set):
                return 1
            time.sleep(0.1)
        print("[ara-bringup] stopping", flush=True)
        sup.stop_all()
        return 0
    finally:
        if sup.running:
            sup.stop_all()
        probe.close()


if __name__ == "__main__":
    sys.exit(main())
