"""The installed simulator executable, started the `ros2 run` way, talks over real DDS."""

import signal
import time

import pytest
from rclpy.qos import qos_profile_sensor_data

from fish_msgs.msg import BodyKinematics, TorqueCommand


@pytest.fixture
def simulator_process(start_node):
    return start_node("fish_sim", "simulator", "-p", "real_time_factor:=4.0", "-p", "publish_rate:=50.0")


def test_installed_simulator_publishes_and_obeys_torque(ros, simulator_process):
    probe = ros.node("probe")
    received = []
    probe.create_subscription(BodyKinematics, "/fish/kinematics", received.append, qos_profile_sensor_data)
    pub = probe.create_publisher(TorqueCommand, "/fish/torque_cmd", 10)
    assert ros.spin_until(lambda: len(received) >= 20, timeout=30.0), "no kinematics from the simulator process"
    assert max(abs(k.omega) for k in received) < 1e-12  # no torque yet: at rest

    # Wait until the simulator's subscription is matched, then command a steady torque.
    assert ros.spin_until(lambda: pub.get_subscription_count() > 0, timeout=10.0)
    start = time.monotonic()
    while time.monotonic() - start < 5.0 and not (received and received[-1].omega > 0.1):
        msg = TorqueCommand()
        msg.torque = 1.0
        pub.publish(msg)
        ros.spin_until(lambda: False, timeout=0.05)
    assert received[-1].omega > 0.1, "torque sent to the process did not turn the body"
    assert received[-1].header.stamp.sec + received[-1].header.stamp.nanosec * 1e-9 > 0.0

    simulator_process.send_signal(signal.SIGINT)
    out, _ = simulator_process.communicate(timeout=10)
    assert simulator_process.returncode == 0, f"exit {simulator_process.returncode} after SIGINT:\n{out[-4000:]}"
