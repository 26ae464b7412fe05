"""``ara-replay``: publish a rosbag2 (mcap or sqlite3) with its original timing, like ``ros2 bag play``.

    ara-replay BAG [--rate R] [--loop] [--topics T ...] [--remap FROM:=TO ...] [--start-offset S]
               [--wait S] [--settle S] [--keep-stamps] [--namespace NS]

Before playing, it waits until every played topic has a subscriber (at most ``--wait`` s) so the
first frames are not lost. A lab recording replays into the suite with one remap:

    ara-replay lab_bag --remap /camera/depth_registered/points:=points

Header stamps are re-written to the publish time by default (``--keep-stamps`` keeps them): the
suite judges staleness and ordering by capture stamps, and a bag's stamps are from the day it was
recorded, so without this every replayed assessment would be "old". (``ros2 bag play`` keeps the
stamps and relies on ``--clock`` + use_sim_time; no node here needs sim time this way.)
"""

from __future__ import annotations

import argparse
import sys
import time

from ara_bringup.bag import BagError, bag_info, read_messages
from ara_bringup.plan import PlanError, normalize_namespace
from ara_bringup.record_cli import message_class
from ara_bringup.replay import ReplayError, map_topic, parse_remaps, play


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="ara-replay", description=__doc__.split("\n\n")[0])
    ap.add_argument("bag", help="rosbag2 directory")
    ap.add_argument("--rate", type=float, default=1.0, help="playback speed factor")
    ap.add_argument("--loop", action="store_true", help="play again from the start when done")
    ap.add_argument("--topics", nargs="+", metavar="T", help="only these recorded topics")
    ap.add_argument("--remap", nargs="+", default=[], metavar="FROM:=TO", help="publish FROM as TO")
    ap.add_argument("--start-offset", type=float, default=0.0, metavar="S", help="skip the first S seconds")
    ap.add_argument(
        "--wait",
        type=float,
        default=10.0,
        metavar="S",
        help="wait at most S seconds for a subscriber on every topic (0 = do not wait)",
    )
    ap.add_argument(
        "--settle",
        type=float,
        default=0.5,
        metavar="S",
        help="after every topic has a subscriber, wait S more seconds before the first message",
    )
    ap.add_argument("--keep-stamps", action="store_true", help="publish header stamps as recorded")
    ap.add_argument("--namespace", default="/", metavar="NS", help="relative target names resolve in NS")
    ap.add_argument("--quiet", action="store_true")
    args, ros_args = ap.parse_known_args(argv)
    args.ros_args = ros_args
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        ns = normalize_namespace(args.namespace)
        remaps = parse_remaps(args.remap)
        info = bag_info(args.bag)
        if not 0.0 <= args.start_offset < max(info.duration_s, 1e-9) + 1e-9:
            raise ReplayError(f"--start-offset {args.start_offset} outside the bag's {info.duration_s:.2f} s")
        played = [t for t in info.topics if not args.topics or t in args.topics]
        missing = set(args.topics or []) - set(info.topics)
        if missing:
            raise BagError(f"topics {sorted(missing)} are not in the bag (it has {sorted(info.topics)})")
        unknown_remaps = [s for s in remaps if s not in info.topics and "/" + s.lstrip("/") not in info.topics]
        if unknown_remaps:
            raise ReplayError(f"remap sources {unknown_remaps} are not topics of the bag ({sorted(info.topics)})")
    except (PlanError, BagError, ReplayError) as exc:
        print(f"ara-replay: {exc}", file=sys.stderr)
        return 2
    if not args.quiet:
        print(info.describe(), flush=True)

    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    rclpy.init(args=["ara-replay", *args.ros_args])
    node = rclpy.create_node("ara_replay", namespace=ns)
    pubs = {}
    try:
        for topic in played:
            msgtype = info.topics[topic][0]
            target = map_topic(topic, remaps)
            # deep history: a reliable reader that falls behind (a loaded machine) is repaired, not skipped
            qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
            pubs[topic] = node.create_publisher(message_class(msgtype), target, qos)
            if not args.quiet:
                print(f"[ara-replay] {topic} -> {pubs[topic].topic_name} ({msgtype})", flush=True)
        if args.wait > 0:
            deadline = time.monotonic() + args.wait
            while time.monotonic() < deadline and rclpy.ok():
                lonely = [p.topic_name for p in pubs.values() if p.get_subscription_count() == 0]
                if not lonely:
                    break
                time.sleep(0.05)
            else:
                lonely = [p.topic_name for p in pubs.values() if p.get_subscription_count() == 0]
                if lonely:
                    print(f"[ara-replay] no subscriber after {args.wait:.1f} s on {lonely}: playing anyway", flush=True)
            # DDS discovery is asymmetric: the publisher sees the subscriber a moment before the
            # subscriber has matched the publisher, and a volatile reader drops what it receives
            # before that. Without this pause the first frame is lost on a loaded machine.
            if args.settle > 0:
                time.sleep(args.settle)

        def publish(topic, msg, data):
            pubs[topic].publish(data)

        def progress(stats, t):
            if not args.quiet:
                print(
                    f"[ara-replay] {args.start_offset + t:6.2f} / {info.duration_s:.2f} s  {stats.published} messages",
                    flush=True,
                )

        stats = play(
            lambda: read_messages(args.bag, played, args.start_offset),
            publish,
            rate=args.rate,
            loop=args.loop,
            restamp_headers=not args.keep_stamps,
            should_stop=lambda: not rclpy.ok(),
            progress=progress,
        )
        # Reliable readers must have the last messages before this process (the writer) goes away.
        from rclpy.duration import Duration

        for pub in pubs.values():
            if not pub.wait_for_all_acked(Duration(seconds=5.0)):
                print(f"[ara-replay] {pub.topic_name}: not every subscriber acknowledged the last messages", flush=True)
        print(
            f"[ara-replay] done: {stats.published} messages, {stats.loops} loop(s), "
            f"max lateness {stats.max_lateness_s * 1e3:.1f} ms",
            flush=True,
        )
    except KeyboardInterrupt:
        pass
    except (BagError, ReplayError) as exc:
        print(f"ara-replay: {exc}", file=sys.stderr)
        return 2
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
