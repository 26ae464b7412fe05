"""Per-session ROS environment: a private domain, loopback discovery, a temporary log dir."""

from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path

# Domain IDs 1..101 are safe with Fast DDS's default port mapping (a port per participant).
_DOMAIN_RANGE = range(1, 102)
_held_lock = None  # keeps the lock file open for the life of the session


def repo_root() -> Path:
    """The workspace root (the folder holding ``Makefile`` and the ``ara_*`` packages)."""
    return Path(__file__).resolve().parents[2]


def shared_data_dir() -> Path:
    """``../shared/data`` beside the workspace (present on CI, absent on a user's clone)."""
    return repo_root().parent / "shared" / "data"


def _claim_domain() -> int:
    """Claim a domain ID no other running test session holds (an flock per ID)."""
    global _held_lock
    lock_dir = Path(tempfile.gettempdir()) / "ara_ros_domains"
    lock_dir.mkdir(exist_ok=True)
    start = os.getpid() % len(_DOMAIN_RANGE)
    ids = list(_DOMAIN_RANGE)
    for i in range(len(ids)):
        domain = ids[(start + i) % len(ids)]
        f = open(lock_dir / f"{domain}.lock", "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _held_lock = f
        return domain
    raise RuntimeError(f"no free ROS domain ID in {lock_dir}: too many test sessions running")


def configure_ros_environment() -> dict[str, str]:
    """Set the ROS variables for this process and every node process it starts.

    Must run before rclpy is imported. A free domain ID is claimed; ``ARA_TEST_KEEP_DOMAIN=1``
    keeps an explicit ``ROS_DOMAIN_ID`` instead (to watch a test from another shell).
    """
    if "ARA_TEST_DOMAIN_CLAIMED" not in os.environ:
        if os.environ.get("ARA_TEST_KEEP_DOMAIN") != "1" or "ROS_DOMAIN_ID" not in os.environ:
            os.environ["ROS_DOMAIN_ID"] = str(_claim_domain())
        os.environ["ARA_TEST_DOMAIN_CLAIMED"] = "1"
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    # Large samples (point clouds) in one shared-memory piece: the suite's profile, as ara-bringup uses.
    from ara_common.share import use_suite_dds_profile

    use_suite_dds_profile()
    os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    if "ARA_TEST_LOG_DIR" not in os.environ:
        log_dir = tempfile.mkdtemp(prefix="ara_ros_log_")
        os.environ["ARA_TEST_LOG_DIR"] = log_dir
        os.environ["ROS_LOG_DIR"] = log_dir
    # Nodes print promptly into their log files.
    os.environ["PYTHONUNBUFFERED"] = "1"
    os.environ.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
    return {k: os.environ[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOG_DIR")}
