"""The simulator node: stands in for the robot's drivers.

Subscribes ``torque_cmd`` (fish_msgs/TorqueCommand); publishes ``kinematics``
(fish_msgs/BodyKinematics), ``odom`` (nav_msgs/Odometry) and ``/clock``. Services ``reset``
(fish_msgs/ResetSimulation) and ``pause`` (std_srvs/SetBool). The physics lives in
fish_sim.models; this node only converts messages and paces time.
"""

from __future__ import annotations

import math

import yaml
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool

from fish_msgs.msg import BodyKinematics, TorqueCommand
from fish_msgs.srv import ResetSimulation
from fish_sim.actuator import TorqueInput
from fish_sim.models import SimulationDiverged, SleighModel
from fish_sim.nodes.common import float_param, spin_node, stamp, text_param
from fish_sim.physics import sleigh

SCENARIOS = ("sleigh",)
SLEIGH_FIELDS = ("m", "I", "b", "c_u", "c_omega")


class SimulatorNode(Node):
    """Advances a model in real time (scaled by real_time_factor) and publishes its state."""

    def __init__(self, **kwargs):
        super().__init__("simulator", namespace=kwargs.pop("namespace", "fish"), **kwargs)
        self.declare_parameter("scenario", "sleigh", text_param(f"scenario to simulate: one of {SCENARIOS}"))
        self.declare_parameter("preset", "low_speed", text_param(f"sleigh preset of §2.4: {sorted(sleigh.PRESETS)}"))
        try:
            defaults = sleigh.preset(self._text("preset"))
        except ValueError as err:
            raise ValueError(f"parameter preset: {err}") from None
        for name in SLEIGH_FIELDS:
            self.declare_parameter(
                f"sleigh.{name}",
                getattr(defaults, name),
                float_param(f"sleigh parameter {name} (eq. 2.6-2.7)", 0.0, 1e3),
            )
        self.declare_parameter("integration_dt", 0.01, float_param("integration step [s]", 1e-4, 0.1))
        self.declare_parameter("publish_rate", 50.0, float_param("kinematics and odometry rate [Hz]", 1.0, 1000.0))
        self.declare_parameter("real_time_factor", 1.0, float_param("simulated seconds per wall second", 0.01, 1000.0))
        self.declare_parameter("torque_limit", 4.0, float_param("actuator torque limit [N m]", 0.0, 1e3))
        self.declare_parameter("torque_timeout", 0.5, float_param("hold a command at most this long [s]", 0.0, 60.0))
        self.declare_parameter(
            "start_paused",
            False,
            text_param("start paused; the pause service (data=false) starts the clock", read_only=True),
        )
        self.declare_parameter("frame_id", "odom", text_param("fixed frame", read_only=True))
        self.declare_parameter("child_frame_id", "base_link", text_param("body frame", read_only=True))

        scenario = self._text("scenario")
        if scenario not in SCENARIOS:
            raise ValueError(f"parameter scenario: unknown scenario {scenario!r}; choose one of {SCENARIOS}")
        self.model = self._build_model(self._sleigh_params_from({}))
        self.torque = TorqueInput(self._float("torque_limit"), self._float("torque_timeout"))
        self.paused = bool(self.get_parameter("start_paused").value)
        self.frame_id = self._text("frame_id")
        self.child_frame_id = self._text("child_frame_id")

        self.pub_kin = self.create_publisher(BodyKinematics, "kinematics", qos_profile_sensor_data)
        self.pub_odom = self.create_publisher(Odometry, "odom", qos_profile_sensor_data)
        self.pub_clock = self.create_publisher(Clock, "/clock", QoSProfile(depth=10))
        self.create_subscription(TorqueCommand, "torque_cmd", self._on_torque, QoSProfile(depth=10))
        self.create_service(ResetSimulation, "reset", self._on_reset)
        self.create_service(SetBool, "pause", self._on_pause)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._timer = None
        self._start_timer()
        self._publish()
        self.get_logger().info(
            f"simulating {scenario} ({self.model.params}), {self._float('publish_rate'):g} Hz, "
            f"real-time factor {self._float('real_time_factor'):g}"
        )

    # --- parameters -------------------------------------------------------------------
    def _float(self, name: str) -> float:
        return float(self.get_parameter(name).value)

    def _text(self, name: str) -> str:
        return str(self.get_parameter(name).value)

    def _sleigh_params_from(self, changes: dict) -> sleigh.SleighParams:
        values = {n: changes.get(f"sleigh.{n}", self._float(f"sleigh.{n}")) for n in SLEIGH_FIELDS}
        return sleigh.SleighParams(**values)

    def _build_model(self, params: sleigh.SleighParams) -> SleighModel:
        return SleighModel(params, dt=self._float("integration_dt"))

    def _on_set_parameters(self, params) -> SetParametersResult:
        changes = {p.name: p.value for p in params}
        if "scenario" in changes and changes["scenario"] != self._text("scenario"):
            return SetParametersResult(successful=False, reason="scenario changes only through the reset service")
        if "preset" in changes and changes["preset"] not in sleigh.PRESETS:
            return SetParametersResult(
                successful=False, reason=f"unknown preset {changes['preset']!r}; choose one of {sorted(sleigh.PRESETS)}"
            )
        for name, value in changes.items():
            if isinstance(value, float) and not math.isfinite(value):
                return SetParametersResult(successful=False, reason=f"{name} must be finite, got {value}")
        try:
            new_params = self._sleigh_params_from(changes)
        except ValueError as err:
            return SetParametersResult(successful=False, reason=str(err))
        # Applied only once every check passed, so a refusal leaves nothing half-set.
        self.model.params = new_params
        if "integration_dt" in changes:
            self.model.dt = float(changes["integration_dt"])
        if "torque_limit" in changes:
            self.torque.limit = float(changes["torque_limit"])
        if "torque_timeout" in changes:
            self.torque.timeout = float(changes["torque_timeout"])
        if {"publish_rate", "real_time_factor"} & changes.keys():
            rate = float(changes.get("publish_rate", self._float("publish_rate")))
            rtf = float(changes.get("real_time_factor", self._float("real_time_factor")))
            self._start_timer(rate, rtf)
        return SetParametersResult(successful=True)

    # --- time -------------------------------------------------------------------------
    def _start_timer(self, rate: float | None = None, rtf: float | None = None) -> None:
        rate = rate or self._float("publish_rate")
        rtf = rtf or self._float("real_time_factor")
        self.period = 1.0 / rate
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer = self.create_timer(self.period / rtf, self._on_tick)

    def _on_tick(self) -> None:
        if self.paused:
            return
        tau = self.torque.torque(self.model.time)
        try:
            self.model.advance(self.period, tau)
        except SimulationDiverged as err:
            self.get_logger().error(f"simulation stopped: {err}")
            self.paused = True
            return
        self._publish()

    # --- messages ---------------------------------------------------------------------
    def _on_torque(self, msg: TorqueCommand) -> None:
        reason = self.torque.command(msg.torque, self.model.time)
        if reason is not None:
            self.get_logger().warn(f"{reason} (refused so far: {self.torque.stats.refused_non_finite})")

    def _publish(self) -> None:
        k = self.model.kinematics()
        t = stamp(k.t)
        msg = BodyKinematics()
        msg.header.stamp = t
        msg.header.frame_id = self.frame_id
        msg.child_frame_id = self.child_frame_id
        msg.x, msg.y, msg.heading = k.x, k.y, k.heading
        msg.u, msg.v, msg.omega = k.u, k.v, k.omega
        msg.link_names = list(k.link_names)
        msg.link_angles = list(k.link_angles)
        msg.link_rates = list(k.link_rates)
        self.pub_kin.publish(msg)

        odom = Odometry()
        odom.header.stamp = t
        odom.header.frame_id = self.frame_id
        odom.child_frame_id = self.child_frame_id
        odom.pose.pose.position.x, odom.pose.pose.position.y = k.x, k.y
        odom.pose.pose.orientation.z = math.sin(0.5 * k.heading)
        odom.pose.pose.orientation.w = math.cos(0.5 * k.heading)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y = k.u, k.v
        odom.twist.twist.angular.z = k.omega
        self.pub_odom.publish(odom)
        self.pub_clock.publish(Clock(clock=t))

    # --- services ---------------------------------------------------------------------
    def _on_reset(self, request, response):
        scenario = request.scenario or self._text("scenario")
        if scenario not in SCENARIOS:
            response.success = False
            response.message = f"unknown scenario {scenario!r}; choose one of {SCENARIOS}"
            response.scenario = self._text("scenario")
            return response
        try:
            overrides = yaml.safe_load(request.overrides_yaml) if request.overrides_yaml.strip() else {}
            if not isinstance(overrides, dict):
                raise ValueError(f"overrides_yaml must be a YAML mapping, got {type(overrides).__name__}")
            if "preset" in overrides:
                base = sleigh.preset(str(overrides.pop("preset")))
                overrides = {**{f"sleigh.{n}": getattr(base, n) for n in SLEIGH_FIELDS}, **overrides}
            unknown = sorted(set(overrides) - {f"sleigh.{n}" for n in SLEIGH_FIELDS})
            if unknown:
                raise ValueError(f"unknown override(s) {unknown}")
            params = self._sleigh_params_from({k: float(v) for k, v in overrides.items()})
        except (ValueError, TypeError, yaml.YAMLError) as err:
            response.success = False
            response.message = f"reset refused: {err}"
            response.scenario = scenario
            return response
        # Keep the declared parameters equal to what runs, so `get_parameters` tells the truth.
        self.set_parameters([Parameter(f"sleigh.{n}", value=float(getattr(params, n))) for n in SLEIGH_FIELDS])
        self.model = self._build_model(params)
        self.torque.reset()
        self._publish()
        response.success = True
        response.message = f"reset to {scenario} with {params}"
        response.scenario = scenario
        return response

    def _on_pause(self, request, response):
        self.paused = bool(request.data)
        response.success = True
        response.message = "paused" if self.paused else "running"
        return response


def main(args=None) -> None:
    spin_node(SimulatorNode, args)


if __name__ == "__main__":
    main()
