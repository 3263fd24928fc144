"""ROS messages to and from plain data, as ros2cli prints and reads them (no rclpy).

``to_data`` turns a generated message (or service request/response) into nested dicts and
lists in field order, which ``echo_text`` prints as the YAML document of ``ros2 topic echo``.
``fill`` sets a message's fields from the mapping of a YAML text (``ros2 service call``,
``ros2 topic pub``): unknown fields are refused with their path, integers are accepted for
floating-point fields, nested messages and sequences of them are built from their types.
"""

from __future__ import annotations

import array
import importlib
from collections.abc import Mapping

import yaml

_FLOATS = {"float", "double", "float32", "float64", "long double"}
_SEQUENCE_PREFIXES = ("sequence<",)
_INTS = {
    **{f"int{n}": (-(2 ** (n - 1)), 2 ** (n - 1) - 1) for n in (8, 16, 32, 64)},
    **{f"uint{n}": (0, 2**n - 1) for n in (8, 16, 32, 64)},
    "octet": (0, 255),
    "char": (0, 255),
    "byte": (0, 255),
}


def to_data(msg):
    """A message as nested dicts (field order) and lists; primitives unchanged."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: to_data(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple, array.array)):
        return [to_data(v) for v in msg]
    if hasattr(msg, "tolist"):  # numpy arrays of fixed-size array fields
        return msg.tolist()
    if isinstance(msg, bytes):
        return list(msg)
    return msg


class _Dumper(yaml.SafeDumper):
    pass


# Keep the message's field order, as ros2 topic echo does.
_Dumper.add_representer(dict, lambda d, data: d.represent_dict(data.items()))


def echo_text(msg) -> str:
    """One message as ``ros2 topic echo`` prints it: its YAML, then a ``---`` line."""
    return yaml.dump(to_data(msg), Dumper=_Dumper, default_flow_style=False, sort_keys=False, allow_unicode=True) + "---\n"


def message_type(type_name: str, kind: str = "msg"):
    """The class of ``pkg/msg/Type`` (or ``pkg/srv/Type`` with kind='srv'); ``pkg/Type`` also works."""
    parts = type_name.strip().split("/")
    if len(parts) == 3 and parts[1] in ("msg", "srv", "action"):
        pkg, kind, name = parts
    elif len(parts) == 2:
        pkg, name = parts
    else:
        raise ValueError(f"not a type name: {type_name!r} (expected pkg/{kind}/Type)")
    try:
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ImportError, AttributeError):
        raise ValueError(f"type {pkg}/{kind}/{name} is not installed (is the workspace sourced?)") from None


def _element_class(field_type: str):
    """The class of a nested field type (``pkg/Type``, ``sequence<pkg/Type>``, ``pkg/Type[3]``)."""
    base = field_type
    for prefix in _SEQUENCE_PREFIXES:
        if base.startswith(prefix):
            base = base[len(prefix) :].split(",")[0].rstrip(">")
    base = base.split("[")[0]
    return message_type(base) if "/" in base else None


def _value(field_type: str, value, where: str):
    cls = _element_class(field_type)
    is_sequence = field_type.startswith(_SEQUENCE_PREFIXES) or field_type.endswith("]")
    if cls is not None:
        if is_sequence:
            if not isinstance(value, list):
                raise ValueError(f"{where}: expected a list of {field_type}, got {value!r}")
            return [fill(cls(), v, f"{where}[{i}]") for i, v in enumerate(value)]
        return fill(cls(), value, where)
    base = field_type.split("<")[-1].split("[")[0].split(",")[0].rstrip(">")
    if is_sequence:
        if not isinstance(value, list):
            raise ValueError(f"{where}: expected a list of {base}, got {value!r}")
        return [_primitive(base, v, f"{where}[{i}]") for i, v in enumerate(value)]
    return _primitive(base, value, where)


def _primitive(base: str, value, where: str):
    """value checked (and ints widened to float) for a primitive field type: the generated
    setters of the wheels do not check types, so a wrong one would fail only when serialized."""
    if base in _FLOATS:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}: expected a number ({base}), got {value!r}")
        return float(value)
    if base in _INTS:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where}: expected an integer ({base}), got {value!r}")
        lo, hi = _INTS[base]
        if not lo <= value <= hi:
            raise ValueError(f"{where}: {value} is out of the range of {base} [{lo}, {hi}]")
        return value
    if base == "boolean" or base == "bool":
        if not isinstance(value, bool):
            raise ValueError(f"{where}: expected true or false, got {value!r}")
        return value
    if base.startswith(("string", "wstring")):
        if not isinstance(value, str):
            raise ValueError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def fill(msg, data, where: str = "message"):
    """Set msg's fields from a mapping (or None for all defaults); returns msg. ValueError names the field."""
    if data is None:
        return msg
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: expected a mapping of fields, got {data!r}")
    fields = msg.get_fields_and_field_types()
    for key, value in data.items():
        if key not in fields:
            raise ValueError(f"{where}: {type(msg).__name__} has no field {key!r}; fields: {list(fields)}")
        try:
            setattr(msg, key, _value(fields[key], value, f"{where}.{key}"))
        except (AssertionError, TypeError) as err:
            raise ValueError(f"{where}.{key}: {err}") from None
    return msg


def fill_from_yaml(msg, text: str):
    """fill() from a YAML text such as ``"{data: false}"``; empty text leaves the defaults."""
    try:
        data = yaml.safe_load(text) if text and text.strip() else None
    except yaml.YAMLError as err:
        raise ValueError(f"not valid YAML: {err}") from None
    return fill(msg, data)
