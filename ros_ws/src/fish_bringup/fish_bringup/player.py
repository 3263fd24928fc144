"""Replay planning: which topics a bag replays under which names and QoS, and when.

Messages are scheduled by log time: a message logged dt after the first one is published
dt / rate wall seconds after playback starts. Topics are filtered by glob patterns and
renamed by ``from:=to`` remappings; the recorded /clock is dropped when the player publishes
its own clock.
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass

from fish_bringup.qos import QosSpec, publisher_qos_for, qos_list_from_yaml


@dataclass(frozen=True)
class TopicPlan:
    """One replayed topic."""

    source: str  # name in the bag
    output: str  # name it is published under
    type: str  # pkg/msg/Type
    qos: QosSpec


def parse_remaps(items) -> dict[str, str]:
    """``["/a:=/b", ...]`` -> {"/a": "/b"}; refuses malformed entries with the reason."""
    out = {}
    for item in items or []:
        if not item:
            continue
        src, sep, dst = str(item).partition(":=")
        if not sep or not src.strip() or not dst.strip():
            raise ValueError(f"remap {item!r} is not of the form from:=to")
        out[src.strip()] = dst.strip()
    return out


def plan_topics(
    topics: dict[str, tuple[str, dict]],
    include: list[str] | None = None,
    exclude: list[str] | None = None,
    remaps: dict[str, str] | None = None,
    publish_clock: bool = True,
) -> list[TopicPlan]:
    """Plans for the bag's topics ({name: (type, channel metadata)}) after filtering and remapping."""
    remaps = remaps or {}
    plans = []
    for name, (type_name, metadata) in sorted(topics.items()):
        if include and not any(fnmatch.fnmatchcase(name, p) for p in include):
            continue
        if exclude and any(fnmatch.fnmatchcase(name, p) for p in exclude):
            continue
        if publish_clock and name == "/clock":
            continue  # the player's own clock replaces it
        offers = qos_list_from_yaml(metadata.get("offered_qos_profiles", ""))
        plans.append(TopicPlan(name, remaps.get(name, name), type_name, publisher_qos_for(offers)))
    return plans


class Timeline:
    """Maps bag log time [ns] to wall time [s] for a rate factor (2.0 = twice as fast)."""

    def __init__(self, rate: float = 1.0):
        if not rate > 0.0:
            raise ValueError(f"rate must be positive, got {rate}")
        self.rate = float(rate)
        self.bag_start_ns = 0
        self.wall_start = 0.0

    def start(self, bag_start_ns: int, wall_now: float) -> None:
        self.bag_start_ns = int(bag_start_ns)
        self.wall_start = float(wall_now)

    def due(self, log_time_ns: int) -> float:
        """Wall time [s] at which a message of this log time is published."""
        return self.wall_start + (log_time_ns - self.bag_start_ns) * 1e-9 / self.rate

    def bag_time(self, wall_now: float) -> int:
        """Bag time [ns] that corresponds to a wall time [s]."""
        return self.bag_start_ns + int(round((wall_now - self.wall_start) * self.rate * 1e9))
