"""Find a package's executables through the ament index, exactly as `ros2 run` does.

`ros2 run <package> <executable>` looks up the package prefix in the ament index and runs
``<prefix>/lib/<package>/<executable>``. The wheel environment has no ros2cli, so the
project resolves executables itself with the same rule.
"""

from __future__ import annotations

import os
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_prefix


class ExecutableNotFound(LookupError):
    """The package or its executable is not in the ament index."""


def list_executables(package: str) -> list[str]:
    """Names of the executables of a package (files in lib/<package>)."""
    try:
        prefix = Path(get_package_prefix(package))
    except PackageNotFoundError:
        raise ExecutableNotFound(
            f"package {package!r} not found in the ament index (is the workspace sourced?)"
        ) from None
    folder = prefix / "lib" / package
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if p.is_file() and os.access(p, os.X_OK))


def resolve_executable(package: str, executable: str) -> Path:
    """Path of ``lib/<package>/<executable>`` under the package's prefix."""
    available = list_executables(package)
    if executable not in available:
        raise ExecutableNotFound(
            f"no executable {executable!r} in package {package!r}; available: {', '.join(available) or 'none'}"
        )
    return Path(get_package_prefix(package)) / "lib" / package / executable
