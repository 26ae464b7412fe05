"""The rclpy side: declared ranges and refusals on a real node, and run_node()'s exit codes and
clean shutdown on SIGINT / SIGTERM in a real process."""

from __future__ import annotations

import dataclasses
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from ara_common.params import ParamError, Spec
from ara_common.ros_node import EXIT_CONFIG, declare, on_set

CHILD = Path(__file__).with_name("run_node_child.py")


@dataclasses.dataclass(frozen=True)
class NodeParams:
    rate: float = 10.0
    window: int = 5
    frame: str = "base_link"
    limits__speed: float = 0.2
    ids: tuple = (1, 2, 3)


SPECS = {
    "ids": Spec("servo ids", 0, 252, read_only=True),
    "rate": Spec("[Hz] rate", 0.5, 50.0),
    "window": Spec("samples", 1, 20),
    "frame": Spec("frame id", read_only=True),
    "limits__speed": Spec("[m/s] top speed", 0.0, 1.0),
}


@pytest.fixture
def node_factory():
    ctx = Context()
    rclpy.init(context=ctx, args=[])
    made = []

    def make(overrides=()):
        node = Node(f"params_{len(made)}", context=ctx, parameter_overrides=list(overrides))
        made.append(node)
        return node

    yield make
    for n in made:
        n.destroy_node()
    rclpy.shutdown(context=ctx)


def test_declare_publishes_descriptors_and_reads_overrides(node_factory):
    node = node_factory([Parameter("limits.speed", value=0.5), Parameter("window", value=7)])
    params = declare(node, NodeParams, SPECS)
    assert params == NodeParams(limits__speed=0.5, window=7)
    assert params.ids == (1, 2, 3)  # a tuple field is declared as an array and read back as a tuple
    desc = node.describe_parameter("rate")
    assert desc.description == "[Hz] rate"
    assert (desc.floating_point_range[0].from_value, desc.floating_point_range[0].to_value) == (0.5, 50.0)
    assert node.describe_parameter("window").integer_range[0].to_value == 20
    assert node.describe_parameter("frame").read_only


def test_out_of_range_override_is_a_param_error(node_factory):
    with pytest.raises(ParamError, match="rate"):
        declare(node_factory([Parameter("rate", value=500.0)]), NodeParams, SPECS)


def test_cross_field_check_is_a_param_error(node_factory):
    def check(p):
        if p.window > p.rate:
            raise ValueError(f"window {p.window} > rate {p.rate}")

    with pytest.raises(ParamError, match="window 7 > rate 5.0"):
        declare(
            node_factory([Parameter("rate", value=5.0), Parameter("window", value=7)]), NodeParams, SPECS, check=check
        )


def test_updates_are_refused_with_a_reason_and_applied_otherwise(node_factory):
    node = node_factory()
    node.params = declare(node, NodeParams, SPECS)
    applied = []

    def apply(candidate):
        if candidate.limits__speed > 0.8:
            raise ValueError("limits.speed above 0.8 m/s needs the slow-zone map")
        applied.append(candidate)

    node.add_on_set_parameters_callback(on_set(node, NodeParams, SPECS, apply))
    ok = node.set_parameters([Parameter("limits.speed", value=0.4)])[0]
    assert ok.successful and node.params.limits__speed == 0.4 and applied[-1] is node.params
    refused = node.set_parameters([Parameter("limits.speed", value=0.9)])[0]
    assert not refused.successful and "slow-zone" in refused.reason
    assert node.params.limits__speed == 0.4  # a refused candidate is not kept
    out = node.set_parameters([Parameter("rate", value=60.0)])[0]
    assert not out.successful and node.get_parameter("rate").value == 10.0
    ro = node.set_parameters([Parameter("frame", value="odom")])[0]
    assert not ro.successful and "read-only" in ro.reason.lower()


@dataclasses.dataclass(frozen=True)
class EmptyArrays:
    home: tuple[float, ...] = ()
    names: tuple[str, ...] = ()


EMPTY_SPECS = {"home": Spec("[rad] folded arm; empty = none"), "names": Spec("joint names")}


def test_empty_array_fields_are_typed_and_may_stay_unset(node_factory):
    node = node_factory()
    node.params = declare(node, EmptyArrays, EMPTY_SPECS)
    assert node.params == EmptyArrays()  # unset reads as the empty default
    node.add_on_set_parameters_callback(on_set(node, EmptyArrays, EMPTY_SPECS))
    assert node.set_parameters([Parameter("home", value=[0.5, -0.25])])[0].successful
    assert node.params.home == (0.5, -0.25)
    assert not node.set_parameters([Parameter("home", value=["a"])])[0].successful  # doubles only
    assert node.set_parameters([Parameter("names", value=["j1"])])[0].successful
    given = node_factory([Parameter("home", value=[1.0, 2.0]), Parameter("names", value=["a", "b"])])
    assert declare(given, EmptyArrays, EMPTY_SPECS) == EmptyArrays(home=(1.0, 2.0), names=("a", "b"))


class _Child:
    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, str(CHILD), *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line)

    def wait_for(self, prefix: str, timeout: float = 60.0) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                if self.proc.poll() is not None and self.lines.empty():
                    break
                continue
            self.seen.append(line)
            if line.startswith(prefix):
                return line
        raise AssertionError(f"no line {prefix!r}; output:\n{''.join(self.seen)}")

    def finish(self, timeout: float = 60.0) -> tuple[int, str]:
        rc = self.proc.wait(timeout)
        time.sleep(0)  # the pump ends with the pipe
        while True:
            try:
                self.seen.append(self.lines.get(timeout=1.0))
            except queue.Empty:
                break
        return rc, "".join(self.seen)

    def kill(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)


@pytest.mark.parametrize("sig, threads", [(signal.SIGINT, "1"), (signal.SIGTERM, "1"), (signal.SIGINT, "3")])
def test_run_node_stops_cleanly_on_a_signal(sig, threads):
    child = _Child("spin", threads)
    try:
        assert child.wait_for("READY") == "READY rate=10.0\n"
        child.proc.send_signal(sig)
        rc, out = child.finish()
    finally:
        child.kill()
    assert rc == 0, out
    assert "ON_STOP" in out and "Traceback" not in out and "KeyboardInterrupt" not in out


def test_run_node_exits_2_on_a_bad_parameter_without_traceback():
    child = _Child("spin", "1", "--ros-args", "-p", "rate:=1000.0")
    try:
        rc, out = child.finish()
    finally:
        child.kill()
    assert rc == EXIT_CONFIG, out
    assert out.startswith("run_node_child: cannot start: rate") and "Traceback" not in out


def test_run_node_config_error_and_crash_exit_codes():
    bad = _Child("config_error")
    crash = _Child("crash")
    try:
        rc_bad, out_bad = bad.finish()
        rc_crash, out_crash = crash.finish()
    finally:
        bad.kill()
        crash.kill()
    assert rc_bad == EXIT_CONFIG and out_bad.strip() == "run_node_child: cannot start: rate=1e9 outside [0.1, 100.0]"
    assert rc_crash == 1 and "RuntimeError: a bug" in out_crash  # a bug keeps its traceback
