"""Small helpers shared by the rclpy adapters: time stamps, parameter descriptors, warnings, main()."""

from __future__ import annotations

import math

import rclpy
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException

from fish_sim.throttle import WarningThrottle


def stamp(t: float) -> Time:
    """A builtin_interfaces/Time for t seconds of simulation time."""
    sec = math.floor(t)
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nsec)


def seconds(msg_time) -> float:
    """Seconds of a builtin_interfaces/Time."""
    return msg_time.sec + msg_time.nanosec * 1e-9


def float_param(description: str, lo: float, hi: float, read_only: bool = False) -> ParameterDescriptor:
    """Descriptor of a float parameter in [lo, hi]."""
    return ParameterDescriptor(
        description=description,
        floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)],
        read_only=read_only,
    )


def int_param(description: str, lo: int, hi: int, read_only: bool = False) -> ParameterDescriptor:
    """Descriptor of an integer parameter in [lo, hi]."""
    return ParameterDescriptor(
        description=description,
        integer_range=[IntegerRange(from_value=int(lo), to_value=int(hi), step=1)],
        read_only=read_only,
    )


def text_param(description: str, read_only: bool = False) -> ParameterDescriptor:
    return ParameterDescriptor(description=description, read_only=read_only)


class ThrottledWarnings:
    """A node's repeated warnings, each cause said once per period [s] with its count so far.

    ``log`` defaults to the node's logger; tests pass a list's append to read what was said.
    """

    def __init__(self, node, period: float = 1.0, log=None, clock=None):
        self.throttle = WarningThrottle(period) if clock is None else WarningThrottle(period, clock)
        self.log = log or node.get_logger().warning

    def __call__(self, cause: str, text: str) -> bool:
        """Count cause; log text (with the count) when due. True when it was logged."""
        line = self.throttle(cause, text)
        if line is not None:
            self.log(line)
        return line is not None

    def count(self, cause: str) -> int:
        return self.throttle.count(cause)


def spin_node(node_factory, args=None) -> None:
    """Build a node, spin it until shutdown, and clean up (docs/architecture.md: node conventions)."""
    rclpy.init(args=args)
    node = None
    try:
        node = node_factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # SIGINT shut the context down while a callback ran, and its publish on the closed context
        # failed (RCLError): that is the shutdown that was asked for, not an error of the node.
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
