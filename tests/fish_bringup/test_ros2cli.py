"""The ros2cli introspection CLI: library formatting and YAML filling, and each verb against a simulator."""

import os
import subprocess
import sys
import threading

import pytest
import yaml
from geometry_msgs.msg import PoseStamped
from std_srvs.srv import SetBool

from fish_bringup import cli_format as fmt
from fish_bringup.msg_yaml import echo_text, fill, fill_from_yaml, message_type, to_data
from fish_msgs.msg import LateralLine


# --- library -----------------------------------------------------------------------------
def test_yaml_fills_nested_fields_and_sequences_and_refuses_unknown_ones():
    msg = fill_from_yaml(PoseStamped(), "{header: {frame_id: odom, stamp: {sec: 3}}, pose: {position: {x: 1, y: 2.5}}}")
    assert msg.header.frame_id == "odom" and msg.header.stamp.sec == 3
    assert msg.pose.position.x == 1.0 and isinstance(msg.pose.position.x, float)  # an int for a float field
    ll = fill(LateralLine(), {"pressure": [1, 2.5], "sensor_positions": [{"x": 0.1}, {"y": -0.2}]})
    assert list(ll.pressure) == [1.0, 2.5] and [p.y for p in ll.sensor_positions] == [0.0, -0.2]
    with pytest.raises(ValueError, match=r"message\.pose\.position: Point has no field 'w'"):
        fill_from_yaml(PoseStamped(), "{pose: {position: {w: 1}}}")
    with pytest.raises(ValueError, match="header.frame_id"):
        fill(PoseStamped(), {"header": {"frame_id": 5}})
    assert fill_from_yaml(SetBool.Request(), "").data is False
    assert message_type("std_srvs/srv/SetBool", "srv") is SetBool
    with pytest.raises(ValueError, match="not installed"):
        message_type("nope_msgs/msg/Nothing")


def test_echo_text_is_the_yaml_of_the_fields_in_order_then_a_separator():
    msg = fill(LateralLine(), {"header": {"frame_id": "base_link"}, "pressure": [101325.0, 101326.5]})
    text = echo_text(msg)
    assert text.endswith("\n---\n")
    assert list(yaml.safe_load(text.split("---")[0])) == list(LateralLine.get_fields_and_field_types())
    assert yaml.safe_load(text.split("---")[0]) == to_data(msg)
    assert "pressure:\n- 101325.0\n- 101326.5\n" in text


def test_cli_format_shapes():
    assert fmt.topic_lines([("/b", ["x/msg/B"]), ("/a", ["x/msg/A"])], True) == ["/a [x/msg/A]", "/b [x/msg/B]"]
    assert fmt.node_lines([("simulator", "/fish"), ("probe", "/")]) == ["/fish/simulator", "/probe"]
    w = fmt.RateWindow()
    for i in range(11):
        w.add(0.1 * i)
    assert w.text().splitlines()[0] == "average rate: 10.000"
    assert w.text().splitlines()[1].startswith("\tmin: 0.100s max: 0.100s std dev: 0.0000") and w.text().endswith("window: 11")
    assert fmt.value_text(1.5) == "Double value is: 1.5" and fmt.value_text(True) == "Boolean value is: True"
    assert fmt.value_text([1, 2]) == "Integer values are: [1, 2]" and fmt.value_text(None) == "Parameter not set."
    assert fmt.value_from_text("2") == 2 and fmt.value_from_text("2.0") == 2.0 and fmt.value_from_text("abc") == "abc"
    assert fmt.set_result_text(False, "out of range") == "Setting parameter failed: out of range"


# --- verbs against a running simulator ---------------------------------------------------
@pytest.fixture(scope="module")
def simulator():
    """A realtime sleigh simulator in this process, spun in a thread, for the CLI processes to talk to."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from fish_sim.nodes.simulator import SimulatorNode

    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    executor = SingleThreadedExecutor(context=context)
    node = SimulatorNode(context=context, parameter_overrides=[Parameter("real_time_factor", value=1.0)])
    executor.add_node(node)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.01)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield node
    finally:
        stop.set()
        thread.join(5)
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)


def _cli(*args, timeout=60):
    proc = subprocess.run(
        [sys.executable, "-m", "fish_bringup.nodes.ros2cli", *args], capture_output=True, text=True, timeout=timeout
    )
    return proc.returncode, proc.stdout, proc.stderr


def test_topic_list(simulator):
    code, out, err = _cli("topic", "list")
    assert code == 0, err
    lines = out.splitlines()
    assert lines == sorted(lines) and {"/fish/kinematics", "/fish/odom", "/clock", "/tf"} <= set(lines)
    code, out, _ = _cli("topic", "list", "-t")
    assert "/fish/kinematics [fish_msgs/msg/BodyKinematics]" in out.splitlines()


def test_topic_echo_once(simulator):
    code, out, err = _cli("topic", "echo", "/fish/kinematics", "--once")
    assert code == 0, err
    assert out.count("---\n") == 1
    doc = yaml.safe_load(out.split("---")[0])
    assert doc["header"]["frame_id"] == "odom" and doc["child_frame_id"] == "base_link" and isinstance(doc["x"], float)


def test_topic_hz(simulator):
    code, out, err = _cli("topic", "hz", "/clock", "--duration", "3.5")
    assert code == 0, err
    rates = [float(line.split(": ")[1]) for line in out.splitlines() if line.startswith("average rate:")]
    assert len(rates) >= 2 and 70.0 < rates[-1] < 130.0, out  # /clock at 100 Hz of sim time, real time factor 1
    assert "\tmin: " in out and " window: " in out


def test_node_list(simulator):
    code, out, err = _cli("node", "list")
    assert code == 0, err
    assert "/fish/simulator" in out.splitlines() and "_ros2cli" not in out


def test_param_list_get_set(simulator):
    code, out, err = _cli("param", "list", "/fish/simulator")
    assert code == 0, err
    assert "  real_time_factor" in out.splitlines() and "  sleigh.b" in out.splitlines()
    assert _cli("param", "get", "/fish/simulator", "real_time_factor")[1] == "Double value is: 1.0\n"
    assert _cli("param", "get", "/fish/simulator", "scenario")[1] == "String value is: sleigh\n"
    code, out, _ = _cli("param", "set", "/fish/simulator", "torque_limit", "3.5")
    assert (code, out) == (0, "Set parameter successful\n")
    assert simulator.get_parameter("torque_limit").value == 3.5
    code, out, _ = _cli("param", "set", "/fish/simulator", "torque_limit", "1e9")  # out of its range
    assert code == 1 and out.startswith("Setting parameter failed")
    assert simulator.get_parameter("torque_limit").value == 3.5
    code, _, err = _cli("--timeout", "1", "param", "get", "/fish/nobody", "x")
    assert code == 1 and "Node not found" in err


def test_service_call(simulator):
    code, out, err = _cli("service", "call", "/fish/pause", "std_srvs/srv/SetBool", "{data: true}")
    assert code == 0, err
    assert out.startswith("requester: making request: std_srvs.srv.SetBool_Request(data=True)\n\nresponse:\n")
    assert "std_srvs.srv.SetBool_Response(success=True, message='paused')" in out
    assert simulator.paused
    code, out, err = _cli("service", "call", "/fish/pause", "std_srvs/srv/SetBool", "{data: false}")
    assert code == 0 and not simulator.paused
    code, _, err = _cli("service", "call", "/fish/pause", "std_srvs/srv/SetBool", "{dta: false}")
    assert code == 1 and "has no field 'dta'" in err
