"""A private ROS domain for a simulated suite (no rclpy): which ``ROS_DOMAIN_ID``, and its environment.

A simulation must never join another ROS graph (a second demo on the machine, or a real robot on
the lab network), so ``ara-demo`` and ``ara-bringup --sim`` run with

- ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (discovery on loopback only; ``ROS_STATIC_PEERS``
  cleared), and
- a domain ID that nobody else on this machine uses, unless the user chose one (``--domain N``,
  or ``ROS_DOMAIN_ID`` in the environment: to watch the run from another shell).

A domain is free when (1) its lock file ``<tmp>/ara_ros_domains/<id>.lock`` can be locked
(``flock``; the ROS test harness claims its domains in the same folder, so demos and test sessions
never share one) and (2) no UDP socket on this machine is bound in the domain's DDS port range
(``/proc/net/udp``, ``udp6``: 250 ports from 7400 + 250 * id, the RTPS port mapping every DDS
uses), which finds participants of ROS users that take no lock. The lock is held by the process
that chose the domain for as long as it runs (the OS drops it when the process ends, even
killed); the suite's child processes inherit the environment, not the lock.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Iterable

# Domain IDs 1..101: their ports (up to 7400 + 250 * 102) stay below Linux's ephemeral port range
# (32768-), where a random client socket could sit on a participant's port.
DOMAIN_RANGE = range(1, 102)
PORT_BASE, DOMAIN_GAIN = 7400, 250  # the RTPS port mapping: PB + DG * domain (+ offsets < DG)


class DomainError(RuntimeError):
    """No free domain, or an unusable requested one."""


@dataclass
class DomainChoice:
    """The domain a run uses, where it came from, and the lock that keeps it ours (if we took one)."""

    domain: int
    source: str  # "free" (chosen here) | "--domain" | "ROS_DOMAIN_ID"
    lock: IO | None = field(default=None, repr=False)

    def env(self) -> dict[str, str]:
        """The ROS variables of the suite's processes (see the module docstring)."""
        return {"ROS_DOMAIN_ID": str(self.domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": ""}

    def describe(self) -> str:
        """One line for the user: the domain, why, and how a second shell joins it."""
        why = {"free": "a free private domain", "--domain": "from --domain", "ROS_DOMAIN_ID": "from ROS_DOMAIN_ID"}.get(
            self.source, self.source
        )
        return (
            f"ROS domain {self.domain} ({why}, discovery on loopback only); to watch it from another shell: "
            f"export ROS_DOMAIN_ID={self.domain} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"
        )

    def release(self) -> None:
        if self.lock is not None:
            self.lock.close()
            self.lock = None


def domain_ports(domain: int) -> range:
    """The UDP ports DDS participants of ``domain`` bind (discovery and user traffic)."""
    lo = PORT_BASE + DOMAIN_GAIN * domain
    return range(lo, lo + DOMAIN_GAIN)


def bound_udp_ports(tables: Iterable[str | os.PathLike] = ("/proc/net/udp", "/proc/net/udp6")) -> set[int]:
    """Local ports of the UDP sockets on this machine (an unreadable table counts as empty)."""
    ports: set[int] = set()
    for table in tables:
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            parts = line.split()
            if len(parts) > 1 and ":" in parts[1]:
                try:
                    ports.add(int(parts[1].rsplit(":", 1)[1], 16))
                except ValueError:
                    continue
    return ports


def domain_in_use(domain: int, ports: set[int]) -> bool:
    """Whether a participant of ``domain`` runs here (a bound port in its range)."""
    r = domain_ports(domain)
    return any(p in r for p in ports)


def lock_dir() -> Path:
    return Path(tempfile.gettempdir()) / "ara_ros_domains"


def claim_free_domain(
    ports: set[int] | None = None, start: int | None = None, locks: Path | None = None
) -> DomainChoice:
    """Lock the first free domain (see the module docstring), searching from ``start`` (default:
    by pid, so that simultaneous starts try different ones first)."""
    locks = locks or lock_dir()
    locks.mkdir(parents=True, exist_ok=True)
    ports = bound_udp_ports() if ports is None else ports
    ids = list(DOMAIN_RANGE)
    first = (os.getpid() if start is None else start) % len(ids)
    for i in range(len(ids)):
        domain = ids[(first + i) % len(ids)]
        if domain_in_use(domain, ports):
            continue
        f = open(locks / f"{domain}.lock", "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        return DomainChoice(domain, "free", f)
    raise DomainError(f"no free ROS domain in {ids[0]}..{ids[-1]} (locks in {locks}): pass --domain N")


def choose_domain(requested: int | None, environ: dict | None = None, **kw) -> DomainChoice:
    """``--domain N`` if given, else ``ROS_DOMAIN_ID`` if set, else a free private domain."""
    environ = os.environ if environ is None else environ
    if requested is not None:
        return DomainChoice(check_domain(requested), "--domain")
    text = environ.get("ROS_DOMAIN_ID", "").strip()
    if text:
        try:
            return DomainChoice(check_domain(int(text)), "ROS_DOMAIN_ID")
        except ValueError as exc:
            raise DomainError(f"ROS_DOMAIN_ID={text!r} is not a domain ID 0..232") from exc
    return claim_free_domain(**kw)


def check_domain(domain: int) -> int:
    if not 0 <= int(domain) <= 232:
        raise DomainError(f"domain {domain} is not a ROS domain ID (0..232)")
    return int(domain)
