"""The foxglove_bridge node: channels with ros2msg schemas, CDR bytes forwarded, clients independent."""

import pytest
from bringup_helpers import kinematics
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from fish_bringup.foxglove_channels import topic_wanted
from fish_bringup.foxglove_probe import FoxgloveProbe
from fish_bringup.mcap_schema import ros2msg_schema
from fish_bringup.nodes.foxglove_bridge import FoxgloveBridgeNode
from fish_msgs.msg import BodyKinematics


def _bridge(ros, **params):
    overrides = [Parameter("port", value=0), Parameter("discovery_period", value=0.1)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return ros.add(FoxgloveBridgeNode(context=ros.context, parameter_overrides=overrides))


def _client(ros, bridge):
    clients = []

    def connected():
        clients.append(FoxgloveProbe(f"ws://127.0.0.1:{bridge.port}"))
        return True

    assert ros.spin_until(connected, 5.0)
    return clients[0]


def test_topics_are_advertised_with_schemas_and_their_cdr_bytes_arrive(ros):
    source = ros.node("source")
    pub = source.create_publisher(BodyKinematics, "/fish/kinematics", qos_profile_sensor_data)
    bridge = _bridge(ros)
    client = _client(ros, bridge)
    try:
        assert ros.spin_until(lambda: "/fish/kinematics" in client.topics(), 5.0)
        ch = client.topics()["/fish/kinematics"]
        assert (ch["encoding"], ch["schemaEncoding"], ch["schemaName"]) == ("cdr", "ros2msg", "fish_msgs/msg/BodyKinematics")
        assert ch["schema"] == ros2msg_schema("fish_msgs/msg/BodyKinematics")
        assert not bridge.subs  # no client subscribed yet: no ROS subscription either
        client.subscribe("/fish/kinematics")
        assert ros.spin_until(lambda: "/fish/kinematics" in bridge.subs and pub.get_subscription_count() == 1, 5.0)
        sent = [kinematics(i) for i in range(20)]
        for i, msg in enumerate(sent):
            pub.publish(msg)
            ros.spin_until(lambda i=i: client.count("/fish/kinematics") > i, 1.0)
        assert ros.spin_until(lambda: client.count("/fish/kinematics") == 20, 5.0)
        got = [deserialize_message(data, BodyKinematics) for _, data in client.messages["/fish/kinematics"]]
        assert got == sent

        # A topic that appears later is advertised; one whose publisher goes is withdrawn.
        late = source.create_publisher(String, "/fish/late", 10)
        assert ros.spin_until(lambda: "/fish/late" in client.topics(), 5.0)
        source.destroy_publisher(late)
        assert ros.spin_until(lambda: "/fish/late" not in client.topics(), 5.0)
        client.unsubscribe("/fish/kinematics")
        assert ros.spin_until(lambda: not bridge.subs, 5.0)
        assert client.error is None
    finally:
        client.close()


def test_a_second_client_and_one_that_drops_do_not_disturb_the_first(ros):
    source = ros.node("source")
    pub = source.create_publisher(String, "/fish/chatter", 10)
    bridge = _bridge(ros)
    first, second, dropper = _client(ros, bridge), _client(ros, bridge), _client(ros, bridge)
    try:
        assert ros.spin_until(lambda: all("/fish/chatter" in c.topics() for c in (first, second, dropper)), 5.0)
        for c in (first, second, dropper):
            c.subscribe("/fish/chatter")
        assert ros.spin_until(lambda: "/fish/chatter" in bridge.subs and pub.get_subscription_count() == 1, 5.0)
        n = 0

        def send_until(cond):
            nonlocal n

            def step():
                nonlocal n
                pub.publish(String(data=f"m{n}"))
                n += 1
                return cond()

            return ros.spin_until(step, 10.0, 0.02)

        assert send_until(lambda: all(c.count("/fish/chatter") >= 3 for c in (first, second, dropper)))
        dropper.abort()  # no closing handshake
        second.close()
        before = first.count("/fish/chatter")
        assert send_until(lambda: first.count("/fish/chatter") >= before + 20)
        texts = [deserialize_message(d, String).data for _, d in first.messages["/fish/chatter"]]
        numbers = [int(t[1:]) for t in texts]
        assert numbers == list(range(numbers[0], numbers[0] + len(numbers)))  # none lost, in order (reliable)
        assert "/fish/chatter" in bridge.subs  # the first still holds the ROS subscription
        assert first.error is None
    finally:
        first.close()


def test_sim_time_is_broadcast_from_clock(ros):
    source = ros.node("source")
    clock = source.create_publisher(Clock, "/clock", 10)
    bridge = _bridge(ros, use_sim_time=True)
    client = _client(ros, bridge)
    try:
        def tick():
            msg = Clock()
            msg.clock.sec = 42
            clock.publish(msg)
            return 42_000_000_000 in client.times

        assert ros.spin_until(tick, 10.0, 0.05)
        assert "time" in client.server_info["capabilities"]
    finally:
        client.close()


@pytest.mark.parametrize(
    "topic, include, exclude, wanted",
    [
        ("/fish/kinematics", [], [], True),
        ("/fish/_hidden", [], [], False),
        ("/fish/kinematics", ["/fish/*"], ["/fish/kin*"], False),
        ("/tf", ["/fish/*"], [], False),
    ],
)
def test_topic_selection(topic, include, exclude, wanted):
    assert topic_wanted(topic, include, exclude) is wanted


def test_the_port_is_refused_out_of_range(ros):
    with pytest.raises(Exception, match="port"):
        _bridge(ros, port=70000)


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_bringup_demo_with_foxglove_serves_the_graph_live():
    import signal
    import subprocess
    import sys
    import threading
    import time

    from tf2_msgs.msg import TFMessage

    from fish_bringup.graph_config import load_graph

    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "fish_bringup.nodes.bringup", "demo", "--foxglove", str(port), "--timeout", "120"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines = []
    threading.Thread(target=lambda: lines.extend(iter(proc.stdout.readline, "")), daemon=True).start()
    client = None
    try:
        end = time.monotonic() + 150
        while not any("started the paused simulator" in ln for ln in lines):
            assert proc.poll() is None and time.monotonic() < end, "".join(lines)
            time.sleep(0.1)
        client = FoxgloveProbe(f"ws://127.0.0.1:{port}")
        expected = set(load_graph("demo").expect_topics) | {"/tf", "/tf_static", "/fish/reference_path"}
        assert client.wait(lambda: expected <= set(client.topics()), 20.0), sorted(client.topics())
        for topic, ch in client.topics().items():
            assert ch["encoding"] == "cdr" and ch["schemaEncoding"] == "ros2msg" and ch["schema"], topic
        client.subscribe("/fish/kinematics", "/tf")
        def kinematics():
            return [deserialize_message(d, BodyKinematics) for _, d in list(client.messages["/fish/kinematics"])]

        # It swims, and we see it: x grows (slowly at first, as the swimmer gets going).
        assert client.wait(lambda: client.count("/fish/kinematics") >= 2, 30.0)
        first = kinematics()[0]
        assert client.wait(lambda: kinematics()[-1].x > first.x + 0.05, 90.0), (first, kinematics()[-1])
        assert kinematics()[-1].header.frame_id == "odom"
        # /tf is published with each kinematics sample; on a slow machine few have arrived yet, so wait
        # for ten rather than count them at the moment x first grew.
        assert client.wait(lambda: client.count("/tf") >= 10, 60.0), client.count("/tf")
        tf = deserialize_message(client.messages["/tf"][-1][1], TFMessage)
        assert tf.transforms[0].child_frame_id == "base_link"
        assert client.server_info["capabilities"] == ["time"]  # the graph runs on /clock
    finally:
        if client is not None:
            client.close()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
    assert proc.returncode == 0, "".join(lines)
