"""The simulator node in process: parameters are validated, torque moves the body."""

import math

import pytest
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data

from fish_msgs.msg import BodyKinematics, TorqueCommand
from fish_sim.nodes.simulator import SimulatorNode


@pytest.fixture
def sim(ros):
    node = ros.add(SimulatorNode(context=ros.context, parameter_overrides=[Parameter("real_time_factor", value=20.0)]))
    return node


def test_out_of_range_parameter_is_refused_with_a_reason_and_old_value_kept(sim):
    old = sim.get_parameter("publish_rate").value
    result = sim.set_parameters([Parameter("publish_rate", value=1e6)])[0]
    assert not result.successful
    assert "publish_rate" in result.reason or "range" in result.reason
    assert sim.get_parameter("publish_rate").value == old


def test_inconsistent_sleigh_parameter_is_refused_and_nothing_half_applied(sim):
    m_old = sim.get_parameter("sleigh.m").value
    b_old = sim.get_parameter("sleigh.b").value
    results = sim.set_parameters_atomically([Parameter("sleigh.b", value=0.2), Parameter("sleigh.m", value=0.0)])
    assert not results.successful
    assert "m must be positive" in results.reason
    assert sim.get_parameter("sleigh.m").value == m_old
    assert sim.get_parameter("sleigh.b").value == b_old
    assert sim.model.params.m == m_old and sim.model.params.b == b_old


def test_unknown_preset_is_refused(sim):
    result = sim.set_parameters([Parameter("preset", value="warp")])[0]
    assert not result.successful and "low_speed" in result.reason


def test_torque_turns_the_body_and_nan_torque_is_refused(ros, sim):
    probe = ros.node("probe")
    received = []
    probe.create_subscription(BodyKinematics, "/fish/kinematics", received.append, qos_profile_sensor_data)
    pub = probe.create_publisher(TorqueCommand, "/fish/torque_cmd", 10)
    assert ros.spin_until(lambda: len(received) > 5)
    assert abs(received[-1].omega) < 1e-12  # at rest without torque

    def push(value):
        msg = TorqueCommand()
        msg.torque = value
        pub.publish(msg)

    push(math.nan)
    ros.spin_until(lambda: sim.torque.stats.refused_non_finite > 0, timeout=2.0)
    assert sim.torque.stats.refused_non_finite == 1
    n = len(received)
    push(1.0)
    assert ros.spin_until(lambda: len(received) > n + 10 and received[-1].omega > 0.05)
    assert all(math.isfinite(k.omega) for k in received)
    assert received[-1].header.frame_id == "odom" and received[-1].child_frame_id == "base_link"
