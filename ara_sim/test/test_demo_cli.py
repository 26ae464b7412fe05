"""ara-demo's refusals before anything runs (exit 2, a message, no traceback, no report)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from ara_sim.demo_process import lock_output, read_up_lines

DEMO = str(Path(sys.executable).parent / "ara-demo")


def _run(*args: str, env_drop: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in env_drop}
    return subprocess.run([DEMO, *args], capture_output=True, text=True, timeout=60, env=env)


def test_one_output_folder_is_one_run(tmp_path):
    held = lock_output(tmp_path)
    assert held is not None and lock_output(tmp_path) is None
    p = _run("--out", str(tmp_path), "--domain", "5", "--no-bag")
    assert p.returncode == 2 and "in use by another ara-demo run" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "report.json").exists()
    held.close()
    assert lock_output(tmp_path) is not None


def test_attach_needs_the_suites_domain(tmp_path):
    p = _run("--attach", "--out", str(tmp_path), env_drop=("ROS_DOMAIN_ID",))
    assert p.returncode == 2 and "--attach needs the suite's domain" in p.stderr, p.stderr
    p = _run("--attach", "--out", str(tmp_path), "--domain", "5", "--bringup-log", str(tmp_path / "missing.log"))
    assert p.returncode == 2 and "--bringup-log" in p.stderr and "Traceback" not in p.stderr, p.stderr


def test_the_nodes_bringup_reported_up():
    lines = [
        "[ara-bringup] up       ara_sim/sim_world                      /sim_world              pid 14871   (1.8 s)",
        "[ara-bringup] up       ara_magnet/ara-fake-arduino            fake_arduino            pid 14905   (0.6 s)",
        "[ara-bringup] up       ara_mobile/odometry                    /ara1/odometry          pid 15240   (9.0 s)",
        "[ara-bringup] skip     ara_inspection/inspector               not installed (no executable inspector)",
    ]
    pids, names = {}, []
    read_up_lines(lines, pids, names)
    assert pids == {"ara_sim/sim_world": 14871, "ara_magnet/ara-fake-arduino": 14905, "ara_mobile/odometry": 15240}
    assert names == ["/sim_world", "/ara1/odometry"]  # the fake Arduino is no node in the graph
