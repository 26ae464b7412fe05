"""The demo's private ROS domain: chosen, or found free by lock files and bound DDS ports."""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest

from ara_sim.ros_domain import (
    DOMAIN_RANGE,
    DomainError,
    bound_udp_ports,
    choose_domain,
    claim_free_domain,
    domain_in_use,
    domain_ports,
)


def test_a_requested_or_set_domain_is_used_and_a_bad_one_refused():
    c = choose_domain(7, environ={"ROS_DOMAIN_ID": "3"})
    assert (c.domain, c.source, c.lock) == (7, "--domain", None)
    c = choose_domain(None, environ={"ROS_DOMAIN_ID": " 3 "})
    assert (c.domain, c.source) == (3, "ROS_DOMAIN_ID")
    assert c.env() == {"ROS_DOMAIN_ID": "3", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": ""}
    assert "export ROS_DOMAIN_ID=3 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST" in c.describe()
    with pytest.raises(DomainError, match="not a domain ID"):
        choose_domain(None, environ={"ROS_DOMAIN_ID": "zero"})
    with pytest.raises(DomainError, match="0..232"):
        choose_domain(233, environ={})


def test_a_domain_with_a_bound_port_or_a_held_lock_is_skipped(tmp_path):
    d = DOMAIN_RANGE[0]
    busy = {domain_ports(d)[12]}  # a participant's unicast port in domain d
    c = claim_free_domain(ports=busy, start=0, locks=tmp_path)
    assert c.domain == d + 1 and c.source == "free"
    c2 = claim_free_domain(ports=set(), start=0, locks=tmp_path)  # d is free now, d + 1 is held by c
    assert c2.domain == d
    c3 = claim_free_domain(ports=set(), start=0, locks=tmp_path)
    assert c3.domain == d + 2
    c.release()
    assert claim_free_domain(ports=set(), start=0, locks=tmp_path).domain == d + 1
    assert not domain_in_use(d, {domain_ports(d).start - 1, domain_ports(d).stop})


def test_two_processes_never_claim_the_same_domain(tmp_path):
    """A second process (another ara-demo) searching from the same start gets another domain for
    as long as the first one runs, and the first one's domain once it has ended (even killed)."""
    code = (
        "import sys; from pathlib import Path; from ara_sim.ros_domain import claim_free_domain; "
        "c = claim_free_domain(ports=set(), start=0, locks=Path(sys.argv[1])); print(c.domain, flush=True); "
        "sys.stdin.read()"
    )
    first = subprocess.Popen(
        [sys.executable, "-c", code, str(tmp_path)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        held = int(first.stdout.readline())
        mine = claim_free_domain(ports=set(), start=0, locks=tmp_path)
        assert mine.domain != held
        mine.release()
    finally:
        first.kill()
        first.wait(10)
    assert claim_free_domain(ports=set(), start=0, locks=tmp_path).domain == held


def test_a_bound_udp_socket_marks_its_domain_in_use(tmp_path):
    """The real /proc/net/udp: a socket bound in a domain's port range (as a DDS participant's)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for d in reversed(DOMAIN_RANGE):  # the highest domains are the least likely in use
            try:
                sock.bind(("127.0.0.1", domain_ports(d)[200]))
                break
            except OSError:
                continue
        else:
            pytest.fail("no port to bind")
        assert domain_in_use(d, bound_udp_ports())
        assert claim_free_domain(ports=bound_udp_ports(), start=list(DOMAIN_RANGE).index(d), locks=tmp_path).domain != d
    finally:
        sock.close()
    assert bound_udp_ports(["/nonexistent/udp"]) == set()
