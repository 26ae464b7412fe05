"""stop_processes(): SIGINT first, then SIGTERM, then SIGKILL, and the children of a group go too."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from ara_common.process import escalation, stop_process, stop_processes

# A child that says READY once its handlers are set, then ignores the signals it is told to.
_CHILD = """
import signal, sys, time
# a job started in the background by a non-interactive shell inherits SIGINT ignored: undo that
signal.signal(signal.SIGINT, signal.SIG_DFL)
for name in sys.argv[1:]:
    signal.signal(getattr(signal, name), signal.SIG_IGN)
print("READY", flush=True)
while True:
    time.sleep(0.05)
"""


def _start(*ignored: str, group: bool = True) -> subprocess.Popen:
    p = subprocess.Popen(
        [sys.executable, "-c", _CHILD, *ignored], stdout=subprocess.PIPE, text=True, start_new_session=group
    )
    assert p.stdout.readline().strip() == "READY"
    return p


def test_each_process_stops_at_the_first_signal_it_obeys():
    polite = _start()
    stubborn = _start("SIGINT")
    deaf = _start("SIGINT", "SIGTERM")
    codes = stop_processes([polite, stubborn, deaf], escalation(1.0, 1.0, 5.0))
    assert codes == [-signal.SIGINT, -signal.SIGTERM, -signal.SIGKILL]


def test_a_process_without_its_own_group_is_still_stopped():
    p = _start(group=False)
    assert stop_process(p, escalation(5.0)) == -signal.SIGINT


def test_children_left_in_the_group_are_killed():
    parent = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import subprocess, sys, time\n"
            "c = subprocess.Popen([sys.executable, '-c', 'import signal, time\\n"
            "signal.signal(signal.SIGINT, signal.SIG_IGN)\\nwhile True: time.sleep(0.05)'])\n"
            "print(c.pid, flush=True)\n"
            "c.wait()\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    grandchild = int(parent.stdout.readline())
    stop_process(parent, escalation(5.0))
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        try:
            os.kill(grandchild, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        raise AssertionError(f"grandchild {grandchild} outlived the stop")


def test_already_exited_processes_are_fine():
    p = subprocess.Popen([sys.executable, "-c", "pass"], start_new_session=True)
    p.wait()
    assert stop_processes([p]) == [0]
