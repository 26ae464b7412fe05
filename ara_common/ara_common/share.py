"""A package's installed data folder (config/, urdf/, worlds/, msg/), however it was installed.

Two installs exist: a colcon (or ROS Debian) install, where the data lie in
``<prefix>/share/<package>`` and the ament index marks the package under every prefix of
``AMENT_PREFIX_PATH``; and the development install of ``make setup`` (``pip install -e``), where
the package's own folder (the one holding its ``package.xml``) is its share directory. A package
is found through the index or through its own Python module, never through a sibling's path in a
source tree, so the same call works on the robot and in a checkout.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

INDEX = Path("share", "ament_index", "resource_index", "packages")

#: Fast DDS variable naming the XML profile every participant of this machine reads at start.
DDS_PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


class PackageShareError(LookupError):
    """No installed share directory for the package (not installed, or installed without data)."""


def _prefixes() -> list[Path]:
    # AMENT_PREFIX_PATH first (a sourced workspace overlays), then this interpreter's own prefix
    # (the venv, where make setup installs ara_msgs with rosidl).
    out = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    out.append(Path(sys.prefix))
    return out


def _indexed(package: str) -> Path | None:
    for prefix in _prefixes():
        if (prefix / INDEX / package).is_file() and (prefix / "share" / package).is_dir():
            return prefix / "share" / package
    return None


def _development_root(package: str) -> Path | None:
    # An editable install: <root>/<package>/__init__.py, with <root>/package.xml beside it. Run
    # from the workspace root, the import system may first see <root> itself as a namespace
    # package (the folder named like the package); its location is then the root.
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return None
    if spec is None:
        return None
    roots = [Path(spec.origin).resolve().parent.parent] if spec.origin else []
    roots += [Path(loc).resolve() for loc in (spec.submodule_search_locations or []) if not spec.origin]
    for root in roots:
        if (root / "package.xml").is_file() and (root / package / "__init__.py").is_file():
            return root
    return None


def package_share(package: str, *parts: str) -> Path:
    """The share directory of ``package`` (joined with ``parts``).

    Looks in the ament index (``AMENT_PREFIX_PATH``, then ``sys.prefix``), then at the
    development root of the package's Python module. Raises ``PackageShareError`` when neither
    has it; the path returned for ``parts`` is not checked for existence.
    """
    root = _indexed(package) or _development_root(package)
    if root is None:
        raise PackageShareError(
            f"package '{package}' has no share directory: not in the ament index "
            f"(AMENT_PREFIX_PATH, {sys.prefix}) and not a development install with a package.xml"
        )
    return root.joinpath(*parts)


def use_suite_dds_profile(environ=None) -> str | None:
    """Make the suite's Fast DDS profile (ara_common's ``config/fastdds_profile.xml``: a 16 MB
    shared-memory segment, so that a 640 x 480 PointCloud2 goes in one piece instead of as UDP
    fragments that best-effort readers lose) the default of this process and its children, unless
    the caller named a profile in ``FASTRTPS_DEFAULT_PROFILES_FILE``. Call it before rclpy starts.
    Returns the profile in effect (None when neither is there)."""
    environ = os.environ if environ is None else environ
    if environ.get(DDS_PROFILE_VARIABLE):
        return environ[DDS_PROFILE_VARIABLE]
    try:
        profile = package_share("ara_common", "config", "fastdds_profile.xml")
    except PackageShareError:
        return None
    if not profile.is_file():
        return None
    environ[DDS_PROFILE_VARIABLE] = str(profile)
    return str(profile)
