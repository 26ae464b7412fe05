"""ara-bringup's ROS domain: private and loopback-only with --sim, the caller's without."""

from __future__ import annotations

import pytest

from ara_bringup.bringup_cli import choose_ros_domain, parse_args


@pytest.fixture
def env(monkeypatch):
    for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
        monkeypatch.delenv(k, raising=False)
    import os

    return os.environ


def test_sim_runs_in_a_free_private_domain_on_loopback(env, monkeypatch, tmp_path):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))  # the lock files of this test only
    choice = choose_ros_domain(parse_args(["--sim"]))
    assert choice.source == "free" and choice.lock is not None
    assert env["ROS_DOMAIN_ID"] == str(choice.domain) and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert (tmp_path / "ara_ros_domains" / f"{choice.domain}.lock").is_file()
    second = choose_ros_domain(parse_args(["--sim"]))  # (this process now has ROS_DOMAIN_ID: it is kept)
    assert second.domain == choice.domain and second.source == "ROS_DOMAIN_ID"
    choice.release()


def test_sim_with_a_domain_given(env):
    choice = choose_ros_domain(parse_args(["--sim", "--domain", "42"]))
    assert (choice.domain, choice.source, choice.lock) == (42, "--domain", None)
    assert env["ROS_DOMAIN_ID"] == "42" and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_without_sim_the_callers_environment_is_kept(env):
    assert choose_ros_domain(parse_args([])) is None
    assert "ROS_DOMAIN_ID" not in env and "ROS_AUTOMATIC_DISCOVERY_RANGE" not in env
    assert choose_ros_domain(parse_args(["--domain", "5"])) is None and env["ROS_DOMAIN_ID"] == "5"
    with pytest.raises(ValueError, match="0..232"):
        choose_ros_domain(parse_args(["--domain", "300"]))
