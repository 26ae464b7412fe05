"""A minimal node run by run_node() in its own process (driven by test_ros_node.py).

argv[1]: ``spin`` (declare parameters, print READY, spin), ``config_error``, ``crash``.
"""

from __future__ import annotations

import dataclasses
import sys

from ara_common.params import ParamError, Spec
from ara_common.ros_node import declare, run_node


@dataclasses.dataclass(frozen=True)
class ChildParams:
    rate: float = 10.0


SPECS = {"rate": Spec("[Hz] rate", 0.1, 100.0)}


def make_node():
    from rclpy.node import Node

    mode = sys.argv[1]
    if mode == "config_error":
        raise ParamError("rate=1e9 outside [0.1, 100.0]")
    if mode == "crash":
        raise RuntimeError("a bug")
    node = Node("run_node_child")
    node.params = declare(node, ChildParams, SPECS)
    print(f"READY rate={node.params.rate}", flush=True)
    return node


def on_stop(node) -> None:
    import rclpy

    print(f"ON_STOP ok={rclpy.ok()}", flush=True)


if __name__ == "__main__":
    sys.exit(
        run_node(
            make_node,
            name="run_node_child",
            num_threads=int(sys.argv[2]) if len(sys.argv) > 2 and sys.argv[2].isdigit() else 1,
            on_stop=on_stop,
        )
    )
