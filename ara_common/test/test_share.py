"""package_share: the ament index first (AMENT_PREFIX_PATH, then sys.prefix), else the package's
development root found through its own module, never a guessed sibling path."""

import sys
from pathlib import Path

import pytest

from ara_common.share import PackageShareError, package_share, use_suite_dds_profile


def _install(prefix: Path, package: str) -> Path:
    (prefix / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True, exist_ok=True)
    (prefix / "share" / "ament_index" / "resource_index" / "packages" / package).write_text("")
    share = prefix / "share" / package
    (share / "config").mkdir(parents=True)
    return share


def test_an_indexed_package_is_found_under_its_prefix(tmp_path, monkeypatch):
    share = _install(tmp_path / "install", "ara_fake_pkg")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "install"))
    assert package_share("ara_fake_pkg") == share
    assert package_share("ara_fake_pkg", "config", "x.yaml") == share / "config" / "x.yaml"


def test_the_first_prefix_overlays_the_later_ones(tmp_path, monkeypatch):
    first = _install(tmp_path / "overlay", "ara_fake_pkg")
    _install(tmp_path / "underlay", "ara_fake_pkg")
    monkeypatch.setenv("AMENT_PREFIX_PATH", f"{tmp_path / 'overlay'}:{tmp_path / 'underlay'}")
    assert package_share("ara_fake_pkg") == first


def test_a_marker_without_its_share_folder_is_not_an_install(tmp_path, monkeypatch):
    share = _install(tmp_path / "install", "ara_fake_pkg")
    for p in sorted(share.rglob("*"), reverse=True):
        p.rmdir()
    share.rmdir()
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "install"))
    with pytest.raises(PackageShareError, match="ara_fake_pkg"):
        package_share("ara_fake_pkg")


def test_a_development_install_is_its_package_folder(tmp_path, monkeypatch):
    root = tmp_path / "src" / "ara_dev_pkg"
    (root / "ara_dev_pkg").mkdir(parents=True)
    (root / "ara_dev_pkg" / "__init__.py").write_text("")
    (root / "package.xml").write_text("<package/>")
    monkeypatch.syspath_prepend(str(root))
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    assert package_share("ara_dev_pkg", "config") == root.resolve() / "config"


def test_a_module_without_a_package_xml_has_no_share(tmp_path, monkeypatch):
    (tmp_path / "ara_plain_mod").mkdir()
    (tmp_path / "ara_plain_mod" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    with pytest.raises(PackageShareError, match="ara_plain_mod"):
        package_share("ara_plain_mod")


def test_an_unknown_package_raises_with_the_places_looked_in(monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    with pytest.raises(PackageShareError, match=r"no_such_package.*" + sys.prefix.replace("/", r"\/")):
        package_share("no_such_package")


def test_the_workspace_packages_resolve_in_this_install():
    # ara_msgs: built by rosidl into the venv's prefix (indexed); the others: editable installs.
    assert (package_share("ara_msgs", "msg") / "RobotMode.msg").is_file()
    assert (package_share("ara_bringup", "config") / "sim").is_dir()
    assert package_share("ara_sim", "worlds").is_dir()
    assert package_share("ara_inchworm", "urdf", "ara.urdf").is_file()


def test_the_suite_dds_profile_becomes_the_default_unless_the_caller_named_one(tmp_path):
    env = {}
    got = use_suite_dds_profile(env)
    assert (
        got
        == env["FASTRTPS_DEFAULT_PROFILES_FILE"]
        == str(package_share("ara_common", "config", "fastdds_profile.xml"))
    )
    assert "<segment_size>16777216</segment_size>" in Path(got).read_text()
    mine = str(tmp_path / "mine.xml")
    env = {"FASTRTPS_DEFAULT_PROFILES_FILE": mine}
    assert use_suite_dds_profile(env) == mine and env["FASTRTPS_DEFAULT_PROFILES_FILE"] == mine
