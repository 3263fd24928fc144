"""rclpy-side conversions shared by the recorder and player: QoS and message classes."""

from __future__ import annotations

import importlib

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from fish_bringup.mcap_schema import split_type
from fish_bringup.qos import INFINITE_NS, QosSpec


def _name(enum_value) -> str:
    return enum_value.name.lower()


def qos_spec(profile: QoSProfile) -> QosSpec:
    """An rclpy QoS profile (e.g. a publisher's offered QoS) as plain data."""

    def ns(d) -> int:
        return min(int(d.nanoseconds), INFINITE_NS)

    return QosSpec(
        history=_name(profile.history),
        depth=int(profile.depth),
        reliability=_name(profile.reliability),
        durability=_name(profile.durability),
        deadline_ns=ns(profile.deadline),
        lifespan_ns=ns(profile.lifespan),
        liveliness=_name(profile.liveliness),
        liveliness_lease_ns=ns(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def qos_profile(spec: QosSpec) -> QoSProfile:
    """A QoSProfile for a subscription or publisher from plain data (durations left default)."""
    history = HistoryPolicy.KEEP_ALL if spec.history == "keep_all" else HistoryPolicy.KEEP_LAST
    return QoSProfile(
        history=history,
        depth=max(1, int(spec.depth)),
        reliability=ReliabilityPolicy[spec.reliability.upper()],
        durability=DurabilityPolicy[spec.durability.upper()],
        liveliness=LivelinessPolicy.AUTOMATIC,
        lifespan=Duration(),
        deadline=Duration(),
    )


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Type`` (imports ``pkg.msg``)."""
    pkg, name = split_type(type_name)
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError):
        raise LookupError(f"message type {type_name} is not installed (is the workspace sourced?)") from None


def type_hash_text(info) -> str:
    """``RIHS01_<hex>`` of a TopicEndpointInfo, or '' when unknown."""
    text = str(getattr(info, "topic_type_hash", ""))
    return text if text.startswith("RIHS") else ""
