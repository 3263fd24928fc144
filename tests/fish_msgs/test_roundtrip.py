"""Every interface of fish_msgs survives CDR serialization unchanged."""

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from fish_msgs import msg as m
from fish_msgs import srv as s


def _fill(obj, depth=0):
    """Set every field of a message to a distinctive non-default value."""
    for i, (name, typ) in enumerate(obj.get_fields_and_field_types().items()):
        value = getattr(obj, name)
        if typ.startswith("sequence<string") or typ.startswith("string["):
            setattr(obj, name, [f"{name}_{k}" for k in range(3)])
        elif typ.startswith("sequence<geometry_msgs/Point"):
            from geometry_msgs.msg import Point

            setattr(obj, name, [Point(x=0.1 * k, y=-0.2 * k, z=0.0) for k in range(4)])
        elif typ.startswith("sequence<double") or typ.startswith("sequence<float"):
            setattr(obj, name, [math.pi * (k + 1) + i for k in range(5)])
        elif typ.startswith("double[") or typ.startswith("float["):
            n = len(value)
            setattr(obj, name, np.linspace(-1.0, 1.0, n) + i)
        elif typ in ("double", "float"):
            setattr(obj, name, 1.25 + i)
        elif typ.startswith("uint") or typ.startswith("int"):
            setattr(obj, name, 7 + i)
        elif typ == "boolean":
            setattr(obj, name, True)
        elif typ == "string":
            setattr(obj, name, f"value of {name}")
        elif hasattr(value, "get_fields_and_field_types"):
            _fill(value, depth + 1)
        else:
            raise AssertionError(f"test does not know how to fill {name}: {typ}")
    return obj


def _equal(a, b) -> bool:
    for name in a.get_fields_and_field_types():
        x, y = getattr(a, name), getattr(b, name)
        if hasattr(x, "get_fields_and_field_types"):
            if not _equal(x, y):
                return False
        elif isinstance(x, (list, tuple, np.ndarray)) or hasattr(x, "__array__"):
            xs, ys = list(x), list(y)
            if len(xs) != len(ys) or any(
                (p != q) if not hasattr(p, "get_fields_and_field_types") else not _equal(p, q) for p, q in zip(xs, ys)
            ):
                return False
        elif x != y:
            return False
    return True


MESSAGES = [
    m.BodyKinematics,
    m.LateralLine,
    m.TorqueCommand,
    m.PursuitTarget,
    m.WakeEstimate,
    m.ObstacleEstimate,
    m.ScenarioTruth,
    s.ResetSimulation.Request,
    s.ResetSimulation.Response,
    s.StepSimulation.Request,
    s.StepSimulation.Response,
]


@pytest.mark.parametrize("cls", MESSAGES, ids=lambda c: c.__qualname__)
def test_message_round_trips_through_cdr(cls):
    original = _fill(cls())
    assert not _equal(original, cls()), "the filled message must differ from the default"
    data = serialize_message(original)
    back = deserialize_message(data, cls)
    assert _equal(original, back)
    # Bytes are not compared: CDR alignment padding is not guaranteed to be zeroed.
    assert deserialize_message(serialize_message(back), cls) == back or _equal(
        deserialize_message(serialize_message(back), cls), back
    )
