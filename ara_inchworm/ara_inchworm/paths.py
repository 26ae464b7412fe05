"""Where the package's data files (urdf/, config/, data/) are: its share directory (ara_common.share)."""

from pathlib import Path

from ara_common.share import package_share

#: The package's share directory (the package folder itself in a development install).
PACKAGE_ROOT = package_share("ara_inchworm")


def share_path(*parts: str) -> Path:
    """A data file of the package, in its share directory."""
    return package_share("ara_inchworm", *parts)
