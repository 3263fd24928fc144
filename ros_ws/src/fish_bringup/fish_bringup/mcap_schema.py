"""ros2msg schema text for MCAP, as rosbag2 (Jazzy) writes it (docs/bag-format.md).

The schema of ``pkg/msg/Type`` is the raw ``share/pkg/msg/Type.msg`` file, then for every
dependency, once each, depth first: a newline, a line of 80 ``=``, ``MSG: <type token>`` and
that type's raw ``.msg`` text. The type token is written as the field declares it; an
unqualified field type gets its package prefixed.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 string wstring".split()
)
DELIMITER = "=" * 80
_ARRAY = re.compile(r"\[[^\]]*\]$")
_BOUND = re.compile(r"<=\d+$")


class SchemaError(LookupError):
    """A message definition (or one of its dependencies) is not installed."""


def split_type(type_name: str) -> tuple[str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (pkg, Type)."""
    parts = type_name.strip().split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise SchemaError(f"not a message type name: {type_name!r} (expected pkg/msg/Type)")


def field_types(msg_text: str, package: str) -> list[tuple[str, str]]:
    """Non-primitive field types of a .msg text, in order: (token as written, 'pkg/Type')."""
    out = []
    for raw in msg_text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        token = line.split()[0]
        base = _BOUND.sub("", _ARRAY.sub("", token))
        if base in PRIMITIVES:
            continue
        if "/" in base:
            pkg, name = split_type(base)
            out.append((base, f"{pkg}/{name}"))
        else:
            out.append((f"{package}/{base}", f"{package}/{base}"))
    return out


def share_msg_loader(package: str, name: str) -> str:
    """Raw text of ``share/<package>/msg/<name>.msg`` found through the ament index."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        path = Path(get_package_share_directory(package)) / "msg" / f"{name}.msg"
    except PackageNotFoundError:
        raise SchemaError(f"package {package!r} is not in the ament index (is the workspace sourced?)") from None
    if not path.is_file():
        raise SchemaError(f"no message definition {path}")
    return path.read_text()


def ros2msg_schema(type_name: str, loader: Callable[[str, str], str] = share_msg_loader) -> str:
    """Schema text of ``type_name`` (``pkg/msg/Type``) with its full dependency closure."""
    pkg, name = split_type(type_name)
    seen: set[str] = set()

    def closure(pkg: str, name: str) -> str:
        text = loader(pkg, name)
        result = text
        for token, key in field_types(text, pkg):
            if key in seen:
                continue
            seen.add(key)
            dep_pkg, dep_name = key.split("/")
            result += f"\n{DELIMITER}\nMSG: {token}\n" + closure(dep_pkg, dep_name)
        return result

    seen.add(f"{pkg}/{name}")
    return closure(pkg, name)


def schema_name(type_name: str) -> str:
    """The schema name rosbag2 writes: ``pkg/msg/Type``."""
    pkg, name = split_type(type_name)
    return f"{pkg}/msg/{name}"
