"""The process supervisor with plain processes ('up' = a file the process writes): start order,
one line per node, death with log tail, respawn, clean stop."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

from ara_bringup.plan import Launch, NodeSpec
from ara_bringup.supervisor import Supervisor, SupervisorError

from ara_harness import wait_until

CHILD = """
import pathlib, signal, sys, time
name, flag, mode = sys.argv[1], pathlib.Path(sys.argv[2]), sys.argv[3]
print(f"{name}: starting", flush=True)
if mode == "crash":
    print(f"{name}: boom, sensor not found", flush=True)
    sys.exit(3)
stop = []
signal.signal(signal.SIGINT, lambda *a: stop.append(1))
flag.write_text(str(time.time()))
print(f"{name}: up", flush=True)
while not stop:
    time.sleep(0.02)
print(f"{name}: clean exit", flush=True)
"""


def make_launch(tmp_path: Path, name: str, mode: str = "run") -> Launch:
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    flag = tmp_path / f"{name}.up"
    spec = NodeSpec("pkg", name, name, None, ros=False)
    return Launch(spec, [sys.executable, str(script), name, str(flag), mode], "/", [], ready_file=flag)


def test_starts_in_order_reports_and_stops_cleanly(tmp_path):
    lines = []
    ls = [make_launch(tmp_path, n) for n in ("a", "b", "c")]
    sup = Supervisor(ls, tmp_path / "logs", lambda n, ns: False, out=lines.append)
    sup.start_all()
    ups = [line for line in lines if "] up" in line]
    assert [line.split()[2] for line in ups] == ["pkg/a", "pkg/b", "pkg/c"]
    # each started only after the previous one was up
    t = [float(launch.ready_file.read_text()) for launch in ls]
    assert t == sorted(t)
    assert sup.check()
    procs = [r.proc for r in sup.running]
    sup.stop_all()
    assert all(p.returncode == 0 for p in procs)  # SIGINT handled: clean exits
    assert "clean exit" in (tmp_path / "logs" / "a.log").read_text()


def test_a_death_stops_everything_and_names_the_node_with_its_log(tmp_path):
    lines = []
    ls = [make_launch(tmp_path, n) for n in ("a", "b")]
    sup = Supervisor(ls, tmp_path / "logs", lambda n, ns: False, out=lines.append)
    sup.start_all()
    victim = sup.running[0]
    other = sup.running[1].proc
    victim.proc.kill()
    wait_until(lambda: victim.proc.poll() is not None, 5)
    assert not sup.check()
    text = "\n".join(lines)
    assert "died     pkg/a" in text and "a: up" in text  # its last log lines
    assert other.poll() is not None and not sup.running


def test_respawn_restarts_a_killed_node(tmp_path):
    lines = []
    ls = [make_launch(tmp_path, "a")]
    sup = Supervisor(ls, tmp_path / "logs", lambda n, ns: False, out=lines.append, respawn=True)
    sup.start_all()
    first = sup.running[0].proc
    ls[0].ready_file.unlink()
    first.kill()
    first.wait(5)
    assert sup.check()
    second = sup.running[0].proc
    assert second.pid != first.pid and second.poll() is None and ls[0].ready_file.exists()
    assert any("respawned pkg/a" in line for line in lines)
    sup.stop_all()


def test_a_node_dying_during_start_up_fails_the_start_with_its_log(tmp_path):
    lines = []
    ls = [make_launch(tmp_path, "a"), make_launch(tmp_path, "bad", mode="crash"), make_launch(tmp_path, "c")]
    sup = Supervisor(ls, tmp_path / "logs", lambda n, ns: False, out=lines.append)
    with pytest.raises(SupervisorError, match="sensor not found"):
        sup.start_all()
    assert not sup.running and sup.failed.launch.spec.name == "bad"
    assert not ls[2].ready_file.exists()  # never started


def test_start_timeout(tmp_path):
    spec = NodeSpec("pkg", "sleeper", "sleeper", None)  # a ROS node that never shows in the graph
    launch = Launch(spec, [sys.executable, "-c", "import time; time.sleep(30)"], "/", [])
    sup = Supervisor([launch], tmp_path / "logs", lambda n, ns: False, start_timeout=0.5)
    t = time.monotonic()
    with pytest.raises(SupervisorError, match="not up within"):
        sup.start_all()
    assert time.monotonic() - t < 10 and not sup.running


def test_a_node_name_already_in_the_graph_is_not_started_twice(tmp_path):
    """Another suite on this domain already has a node of that name: bringup stops with the reason
    and starts nothing of its own after it (two nodes of one name would mix two graphs)."""
    lines = []
    first = make_launch(tmp_path, "a")
    spec = NodeSpec("pkg", "taken", "surface_assessor", None)  # a ROS node; the graph already has one
    taken = Launch(spec, [sys.executable, "-c", "raise SystemExit(9)"], "/", [])
    in_graph = {("surface_assessor", "/")}
    sup = Supervisor(
        [first, taken], tmp_path / "logs", lambda n, ns: (n, ns) in in_graph, out=lines.append, start_timeout=0.5
    )
    with pytest.raises(SupervisorError, match="already in the ROS graph.*another suite"):
        sup.start_all()
    assert sup.running == [] and not (tmp_path / "logs" / "surface_assessor.log").exists()
    assert "clean exit" in (tmp_path / "logs" / "a.log").read_text()  # what it had started is stopped
    assert any("] wait" in line and "/surface_assessor" in line for line in lines), lines


def test_a_node_of_a_stopped_suite_still_leaving_the_graph_is_waited_for(tmp_path):
    """The graph still shows a node of a suite that has just stopped: it leaves, then ours starts."""
    spec = NodeSpec("pkg", "assessor", "surface_assessor", None)
    launch = Launch(spec, [sys.executable, "-c", "import time; time.sleep(60)"], "/", [])
    answers = iter([True, True, True, False])  # the old one, then gone; then ours is up

    def is_up(name, ns):
        return next(answers, True)

    sup = Supervisor([launch], tmp_path / "logs", is_up, out=lambda s: None, start_timeout=30)
    sup.start_all()
    assert len(sup.running) == 1 and sup.running[0].proc.poll() is None
    sup.stop_all()
