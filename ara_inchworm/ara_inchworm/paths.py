"""Where the package's data files (urdf/, config/) are, in a source, editable or colcon install."""

import sys
from pathlib import Path

#: Folder with the package's data (urdf/, config/) in a source or editable install.
PACKAGE_ROOT = Path(__file__).resolve().parent.parent


def share_path(*parts: str) -> Path:
    """A data file of the package: the source tree first, then an installed share/ara_inchworm."""
    for c in (PACKAGE_ROOT.joinpath(*parts), Path(sys.prefix, "share", "ara_inchworm", *parts)):
        if c.exists():
            return c
    try:  # a colcon install: ask the ament index (only when the files are not beside the code)
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            c = Path(get_package_share_directory("ara_inchworm"), *parts)
            if c.exists():
                return c
        except (PackageNotFoundError, OSError, ValueError):
            pass
    except ImportError:
        pass
    return PACKAGE_ROOT.joinpath(*parts)
