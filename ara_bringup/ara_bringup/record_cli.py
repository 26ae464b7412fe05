"""``ara-record``: record topics into a rosbag2 (mcap) directory, like ``ros2 bag record``.

    ara-record OUT [--topics T ...] [--duration S] [--namespace NS]

Relative topic names resolve in NS (default: the suite's default topics under '/'). A topic is
subscribed as soon as a publisher of it appears (its type is taken from the graph), with a QoS
that matches every publisher (best effort unless all are reliable; transient-local when all
are, so latched topics such as robot_mode are recorded from their last value). Messages are
written as received (serialised CDR, never decoded). Ctrl-C or --duration closes the bag.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

from ara_bringup.bag import BagError, BagWriter, typestore
from ara_bringup.plan import PlanError, normalize_namespace
from ara_bringup.replay import DEFAULT_TOPICS


def message_class(msgtype: str):
    """'sensor_msgs/msg/PointCloud2' -> the rclpy message class."""
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="ara-record", description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="bag directory to create (must not exist)")
    ap.add_argument("--topics", nargs="+", default=list(DEFAULT_TOPICS), metavar="T")
    ap.add_argument("--duration", type=float, default=0.0, metavar="S", help="stop after S seconds (0 = Ctrl-C)")
    ap.add_argument("--namespace", default="/", metavar="NS", help="resolve relative topics in NS")
    ap.add_argument("--quiet", action="store_true")
    args, ros_args = ap.parse_known_args(argv)
    args.ros_args = ros_args
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        ns = normalize_namespace(args.namespace)
        writer = BagWriter(args.out)
    except (PlanError, BagError) as exc:
        print(f"ara-record: {exc}", file=sys.stderr)
        return 2
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    rclpy.init(args=["ara-record", *args.ros_args])
    node = rclpy.create_node("ara_record", namespace=ns)
    wanted = {node.resolve_topic_name(t): t for t in args.topics}
    subs = {}
    ts = typestore()

    def subscribe_new() -> None:
        types = dict(node.get_topic_names_and_types())
        for full in wanted:
            if full in subs or full not in types:
                continue
            msgtype = types[full][0]
            if msgtype not in ts.types:
                print(f"[ara-record] cannot record {full}: type {msgtype} unknown", file=sys.stderr)
                subs[full] = None
                continue
            infos = node.get_publishers_info_by_topic(full)
            reliable = bool(infos) and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
            latched = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
            qos = QoSProfile(
                depth=100,
                reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
            )
            writer.add_topic(full, msgtype)

            def cb(data, topic=full):
                writer.write(topic, time.time_ns(), data)

            subs[full] = node.create_subscription(message_class(msgtype), full, cb, qos, raw=True)
            if not args.quiet:
                print(f"[ara-record] recording {full} ({msgtype})", flush=True)

    t_end = time.monotonic() + args.duration if args.duration > 0 else None
    last_scan = 0.0
    last_report = time.monotonic()
    try:
        while rclpy.ok():
            now = time.monotonic()
            if now - last_scan > 0.2:
                subscribe_new()
                last_scan = now
            rclpy.spin_once(node, timeout_sec=0.05)
            if t_end is not None and time.monotonic() >= t_end:
                break
            if not args.quiet and time.monotonic() - last_report > 2.0:
                last_report = time.monotonic()
                print(f"[ara-record] {sum(writer.counts.values())} messages", flush=True)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        writer.close()  # the mcap summary and metadata.yaml: without them the bag is unreadable
        node.destroy_node()
        rclpy.try_shutdown()
    counts = ", ".join(f"{t}: {c}" for t, c in sorted(writer.counts.items())) or "nothing"
    print(f"[ara-record] wrote {args.out}: {counts}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
