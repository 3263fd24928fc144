"""QoS profiles as plain data: the Jazzy YAML form of rosbag2 and the compatibility rules.

A best-effort publisher delivers nothing to a reliable subscription, and a volatile one
nothing to a transient-local subscription; the recorder therefore subscribes with the weakest
offer, and the player publishes with what every recorded offer had in common.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import yaml

INFINITE_NS = 2**63 - 1  # RMW_DURATION_INFINITE: written as sec 9223372036, nsec 854775807
HISTORY = ("system_default", "keep_last", "keep_all", "unknown")
RELIABILITY = ("system_default", "reliable", "best_effort", "unknown", "best_available")
DURABILITY = ("system_default", "transient_local", "volatile", "unknown", "best_available")
LIVELINESS = ("system_default", "automatic", "manual_by_topic", "unknown", "best_available")


@dataclass(frozen=True)
class QosSpec:
    """One QoS profile; durations in ns (INFINITE_NS = infinite)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False


def _duration(ns: int) -> dict:
    ns = max(0, min(int(ns), INFINITE_NS))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _ns(d) -> int:
    if d is None:
        return INFINITE_NS
    return min(int(d.get("sec", 0)) * 1_000_000_000 + int(d.get("nsec", 0)), INFINITE_NS)


def qos_to_dict(q: QosSpec) -> dict:
    """The Jazzy YAML mapping of one profile (string enums, {sec, nsec} durations)."""
    return {
        "history": q.history,
        "depth": int(q.depth),
        "reliability": q.reliability,
        "durability": q.durability,
        "deadline": _duration(q.deadline_ns),
        "lifespan": _duration(q.lifespan_ns),
        "liveliness": q.liveliness,
        "liveliness_lease_duration": _duration(q.liveliness_lease_ns),
        "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
    }


def qos_from_dict(d: dict) -> QosSpec:
    """Inverse of qos_to_dict; tolerant of missing keys and of Humble's integer enums."""

    def enum(key, names, default):
        v = d.get(key, default)
        if isinstance(v, int):  # older rosbag2 wrote the rmw enum values
            return names[v] if 0 <= v < len(names) else "unknown"
        return str(v)

    return QosSpec(
        history=enum("history", HISTORY, "keep_last"),
        depth=int(d.get("depth", 10)),
        reliability=enum("reliability", RELIABILITY, "reliable"),
        durability=enum("durability", DURABILITY, "volatile"),
        deadline_ns=_ns(d.get("deadline")),
        lifespan_ns=_ns(d.get("lifespan")),
        liveliness=enum("liveliness", LIVELINESS, "automatic"),
        liveliness_lease_ns=_ns(d.get("liveliness_lease_duration")),
        avoid_ros_namespace_conventions=bool(d.get("avoid_ros_namespace_conventions", False)),
    )


def qos_list_to_yaml(profiles: list[QosSpec]) -> str:
    """The ``offered_qos_profiles`` channel metadata string (a YAML sequence)."""
    return yaml.safe_dump([qos_to_dict(q) for q in profiles], sort_keys=False, default_flow_style=False)


def qos_list_from_yaml(text: str) -> list[QosSpec]:
    """Parse ``offered_qos_profiles``; an empty or unreadable value gives []."""
    try:
        data = yaml.safe_load(text) if text else None
    except yaml.YAMLError:
        return []
    return [qos_from_dict(d) for d in data] if isinstance(data, list) else []


def subscription_qos_for(offers: list[QosSpec], depth: int = 1000) -> QosSpec:
    """A subscription QoS that matches every offered profile (the weakest common request)."""
    reliable = bool(offers) and all(q.reliability == "reliable" for q in offers)
    transient = bool(offers) and all(q.durability == "transient_local" for q in offers)
    return QosSpec(
        history="keep_last",
        depth=depth,
        reliability="reliable" if reliable else "best_effort",
        durability="transient_local" if transient else "volatile",
    )


def publisher_qos_for(offers: list[QosSpec], depth: int = 100) -> QosSpec:
    """Publisher QoS for replay: what all recorded offers had in common, else keep_last 10 reliable."""
    if not offers:
        return QosSpec(depth=10)
    reliable = all(q.reliability == "reliable" for q in offers)
    transient = all(q.durability == "transient_local" for q in offers)
    return QosSpec(
        history="keep_last",
        depth=max(depth, *(q.depth for q in offers)),
        reliability="reliable" if reliable else "best_effort",
        durability="transient_local" if transient else "volatile",
    )


def as_dict(q: QosSpec) -> dict:
    return asdict(q)
