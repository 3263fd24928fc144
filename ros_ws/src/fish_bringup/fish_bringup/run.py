"""`ros2 run` for environments without ros2cli: ``python -m fish_bringup.run PKG EXE [ARGS...]``.

Resolves the executable through the ament index (fish_bringup.executables) and replaces this
process with it, passing the remaining arguments (``--ros-args ...`` included) unchanged.
"""

from __future__ import annotations

import os
import sys

from fish_bringup.executables import ExecutableNotFound, list_executables, resolve_executable

USAGE = "usage: ros2run <package> <executable> [arguments...]   (same as `ros2 run`)"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) == 1 and argv[0] not in ("-h", "--help"):
        try:
            print("\n".join(list_executables(argv[0])))
            return 0
        except ExecutableNotFound as err:
            print(f"ros2run: {err}", file=sys.stderr)
            return 1
    if len(argv) < 2 or argv[0] in ("-h", "--help"):
        print(USAGE, file=sys.stderr)
        return 2
    package, executable, rest = argv[0], argv[1], argv[2:]
    try:
        path = resolve_executable(package, executable)
    except ExecutableNotFound as err:
        print(f"ros2run: {err}", file=sys.stderr)
        return 1
    os.execv(str(path), [str(path), *rest])
    return 0  # not reached


if __name__ == "__main__":
    sys.exit(main())
