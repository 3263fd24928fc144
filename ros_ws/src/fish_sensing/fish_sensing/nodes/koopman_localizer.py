"""The koopman_localizer node: where is the upstream obstacle? (§5.3-5.4)

Subscribes ``lateral_line`` (fish_msgs/LateralLine, 10 sensors at 40 Hz, sensor-data QoS), keeps a
sliding window of the last ``window_size`` samples and, every 1/``rate`` seconds of message time,
publishes ``obstacle`` (fish_msgs/ObstacleEstimate): (b, d) from the shipped direct-mode
estimator, the window's DMD eigenvalues and the magnitudes of their amplitudes. Estimates are
driven by the samples' stamps, not the wall clock, so a replayed bag gives the same estimates.
A sample with a wrong number of pressures or a non-finite value is refused with a warning that
says why; the window then restarts and the node keeps running. The science is in
fish_sensing.koopman.estimators (OnlineLocalizer) and fish_sensing.dmd.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from fish_msgs.msg import LateralLine, ObstacleEstimate
from fish_sensing.koopman.estimators import ObstacleEstimator, OnlineLocalizer, model_path, shipped_folder
from fish_sim.nodes.common import ThrottledWarnings, spin_node


def float_param(description: str, lo: float, hi: float) -> ParameterDescriptor:
    return ParameterDescriptor(
        description=description,
        floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)],
    )


def int_param(description: str, lo: int, hi: int, read_only: bool = False) -> ParameterDescriptor:
    return ParameterDescriptor(
        description=description,
        integer_range=[IntegerRange(from_value=int(lo), to_value=int(hi), step=1)],
        read_only=read_only,
    )


def seconds(t: Time) -> float:
    return t.sec + t.nanosec * 1e-9


def stamp(t: float) -> Time:
    sec = math.floor(t)
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nsec)


class KoopmanLocalizerNode(Node):
    """Sliding-window DMD + direct-mode estimator on the lateral line."""

    def __init__(self, **kwargs):
        super().__init__("koopman_localizer", namespace=kwargs.pop("namespace", "fish"), **kwargs)
        self.warn = ThrottledWarnings(self)
        self.declare_parameter(
            "model_path",
            "",
            ParameterDescriptor(
                description="estimator file (.pt); empty takes the shipped direct-mode estimator", read_only=True
            ),
        )
        self.declare_parameter("rate", 4.0, float_param("estimates per second of message time [Hz]", 0.01, 1000.0))
        self.declare_parameter(
            "window_size", 150, int_param("lateral-line samples per window (the estimator's)", 2, 100000, True)
        )
        self.declare_parameter(
            "check_sample_rate",
            True,
            ParameterDescriptor(description="warn when the sensor rate differs from the training rate (40 Hz)"),
        )

        path = self.get_parameter("model_path").value or str(model_path(shipped_folder(), "direct_mode"))
        self.estimator = ObstacleEstimator.load(Path(path))
        window = int(self.get_parameter("window_size").value)
        if window != self.estimator.length:
            raise ValueError(
                f"parameter window_size = {window} but the estimator {path} was trained on {self.estimator.length}"
            )
        rate = float(self.get_parameter("rate").value)
        self.localizer = OnlineLocalizer(self.estimator, 1.0 / rate)
        self.stats = {"received": 0, "refused": 0, "published": 0, "failed": 0}
        self._rate_warned = False

        self.pub = self.create_publisher(ObstacleEstimate, "obstacle", QoSProfile(depth=10))
        # Best effort like the sensor-data profile, with a history deep enough for a busy machine:
        # a dropped sample is caught as a gap in the stamps and restarts the window.
        sensor = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.create_subscription(LateralLine, "lateral_line", self._on_lateral_line, sensor)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.get_logger().info(
            f"{self.estimator.kind} estimator from {path}: {self.estimator.n_sensors} sensors, "
            f"window {window} samples, {rate:g} estimates/s"
        )

    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == "rate":
                value = p.value
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    return SetParametersResult(successful=False, reason=f"rate must be a finite number, got {value!r}")
                if value <= 0.0:
                    return SetParametersResult(successful=False, reason=f"rate must be positive, got {value}")
        for p in params:
            if p.name == "rate":
                self.localizer.set_period(1.0 / float(p.value))
        return SetParametersResult(successful=True)

    def _on_lateral_line(self, msg: LateralLine) -> None:
        self.stats["received"] += 1
        t = seconds(msg.header.stamp)
        if self.get_parameter("check_sample_rate").value and not self._rate_warned and msg.sample_rate > 0:
            if abs(msg.sample_rate - 40.0) > 0.4:
                self._rate_warned = True
                self.get_logger().warn(f"lateral line at {msg.sample_rate:g} Hz; the estimator was trained at 40 Hz")
        try:
            est = self.localizer.push(t, msg.pressure, msg.ambient_pressure, msg.sample_rate)
        except ValueError as err:
            self.stats["refused"] += 1
            self.warn("sample refused", f"refused lateral-line sample at t={t:.3f} s: {err}; the window restarts")
            return
        if est is None:
            return
        if not (math.isfinite(est.b) and math.isfinite(est.d)):
            self.stats["failed"] += 1
            self.warn("non-finite estimate", f"non-finite estimate at t={t:.3f} s; not published")
            return
        out = ObstacleEstimate()
        out.header.stamp = stamp(est.t)
        out.header.frame_id = msg.header.frame_id
        out.b, out.d = est.b, est.d
        out.window_size = est.window_size
        out.window_duration = est.window_duration
        lam = est.dmd.eigenvalues
        out.eigenvalues_real = [float(v) for v in lam.real]
        out.eigenvalues_imag = [float(v) for v in lam.imag]
        out.mode_magnitudes = [float(v) for v in np.abs(est.dmd.amplitudes)]
        self.pub.publish(out)
        self.stats["published"] += 1


def main(args=None) -> None:
    spin_node(KoopmanLocalizerNode, args)


if __name__ == "__main__":
    main()
