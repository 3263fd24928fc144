"""The text of the introspection CLI's verbs, in ros2cli's output shapes (no rclpy).

``ros2 topic list [-t]``, ``ros2 topic hz``, ``ros2 node list``, ``ros2 param list|get|set`` and
``ros2 service call`` print these lines; fish_bringup.nodes.ros2cli gathers the data with rclpy.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable

import yaml


def topic_lines(topics: Iterable[tuple[str, list[str]]], show_types: bool = False) -> list[str]:
    """``ros2 topic list``: one topic a line, sorted; with -t its types in brackets."""
    out = []
    for name, types in sorted(topics):
        out.append(f"{name} [{', '.join(types)}]" if show_types else name)
    return out


def node_lines(nodes: Iterable[tuple[str, str]]) -> list[str]:
    """``ros2 node list``: fully qualified node names, sorted."""
    return sorted(f"{ns.rstrip('/')}/{name}" for name, ns in nodes)


class RateWindow:
    """Receive times [s] of the last ``window`` messages and the statistics ``ros2 topic hz`` prints."""

    def __init__(self, window: int = 10000):
        if window < 2:
            raise ValueError(f"window must be at least 2, got {window}")
        self.times: deque[float] = deque(maxlen=window + 1)

    def add(self, t: float) -> None:
        self.times.append(float(t))

    def text(self) -> str | None:
        """The report (two lines), or None before two messages."""
        if len(self.times) < 2:
            return None
        t = list(self.times)
        gaps = [b - a for a, b in zip(t, t[1:])]
        mean = sum(gaps) / len(gaps)
        std = math.sqrt(sum((g - mean) ** 2 for g in gaps) / len(gaps))
        rate = 1.0 / mean if mean > 0 else math.inf
        return f"average rate: {rate:.3f}\n\tmin: {min(gaps):.3f}s max: {max(gaps):.3f}s std dev: {std:.5f}s window: {len(t)}"


def value_from_text(text: str):
    """A parameter value from the command line, typed as YAML types it (``ros2 param set``)."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


_KIND = {bool: "Boolean", int: "Integer", float: "Double", str: "String"}


def value_text(value) -> str:
    """``ros2 param get``: 'Double value is: 1.5', 'Integer values are: [1, 2]', 'Parameter not set.'."""
    if value is None:
        return "Parameter not set."
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        items = list(value.tolist() if hasattr(value, "tolist") else value)
        kind = _KIND.get(type(items[0]), "String") if items else "String"
        if isinstance(value, (bytes, bytearray)):
            kind = "Byte"
        return f"{kind} values are: {items}"
    return f"{_KIND.get(type(value), 'String')} value is: {value}"


def param_list_lines(names: Iterable[str], node: str | None = None) -> list[str]:
    """``ros2 param list``: a ``/node:`` header when listing several nodes, then names indented by 2."""
    lines = [f"{node}:"] if node is not None else []
    return lines + [f"  {n}" for n in sorted(names)]


def set_result_text(successful: bool, reason: str = "") -> str:
    """``ros2 param set``'s answer."""
    if successful:
        return "Set parameter successful"
    return "Setting parameter failed" + (f": {reason}" if reason else "")


def service_call_text(request, response) -> str:
    """``ros2 service call``'s output: the request as sent, then the response."""
    return f"requester: making request: {request!r}\n\nresponse:\n{response!r}\n"
