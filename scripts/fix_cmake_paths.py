"""Rewrite the build machine's paths hard-coded in the ROS wheels' CMake export files.

The PyPI wheels of ROS 2 Jazzy were built under /opt/python/cp311-cp311; their CMake files
under <venv>/share name that interpreter's include directory and numpy's. CMake refuses any
package depending on a message package until they point at this interpreter (ros-on-pip.md,
trap 2). Idempotent: a file already rewritten is left alone.
"""

import sys
import sysconfig
from pathlib import Path

import numpy

OLD_TO_NEW = {
    "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include": numpy.get_include(),
    "/opt/python/cp311-cp311/include/python3.11": sysconfig.get_paths()["include"],
}


def main() -> int:
    share = Path(sys.prefix) / "share"
    changed = 0
    for path in share.rglob("*.cmake"):
        text = path.read_text(errors="surrogateescape")
        new = text
        for old, repl in OLD_TO_NEW.items():
            new = new.replace(old, repl)
        if new != text:
            path.write_text(new, errors="surrogateescape")
            changed += 1
    print(f"fix_cmake_paths: {changed} CMake files rewritten under {share}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
