"""The recorder node in process: round trip, QoS matching, discovery, sim-time log times."""

from bringup_helpers import assert_rosbags_agrees, kinematics
from mcap.reader import make_reader
from mcap_ros2._dynamic import generate_dynamic
from mcap_ros2.reader import read_ros2_messages
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from fish_bringup.nodes.bringup import GraphProbe
from fish_bringup.nodes.recorder import RecorderNode
from fish_bringup.qos import qos_list_from_yaml
from fish_bringup.reader import bag_info, read_messages
from fish_msgs.msg import BodyKinematics, TorqueCommand


def _recorder(ros, output, **params):
    overrides = [Parameter("output", value=str(output))]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return ros.add(RecorderNode(context=ros.context, parameter_overrides=overrides))


def test_round_trip_every_message_byte_identical_in_order(ros, tmp_path):
    probe = ros.node("source")
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub_static = probe.create_publisher(String, "/fish/description", latched)
    pub_static.publish(String(data="published before the recorder started"))
    rec = _recorder(ros, tmp_path / "bag")
    # A witness keeps the serialized bytes as they travelled (CDR padding bytes are not
    # deterministic, so the bag is compared with the wire bytes, and decoded with the messages).
    witness = ros.node("witness")
    wire = {"/fish/kinematics": [], "/fish/torque_cmd": [], "/fish/late": []}
    types = {"/fish/kinematics": BodyKinematics, "/fish/torque_cmd": TorqueCommand, "/fish/late": String}
    for topic, qos in (("/fish/kinematics", qos_profile_sensor_data), ("/fish/torque_cmd", 10), ("/fish/late", 10)):
        witness.create_subscription(types[topic], topic, wire[topic].append, qos, raw=True)
    pub_kin = probe.create_publisher(BodyKinematics, "/fish/kinematics", qos_profile_sensor_data)
    pub_cmd = probe.create_publisher(TorqueCommand, "/fish/torque_cmd", 10)
    assert ros.spin_until(lambda: pub_kin.get_subscription_count() == 2 and pub_cmd.get_subscription_count() == 2, 10)
    sent = {"/fish/kinematics": [], "/fish/torque_cmd": [], "/fish/late": []}
    pub_late = None
    for i in range(60):
        k = kinematics(i)
        c = TorqueCommand(torque=0.05 * i)
        pub_kin.publish(k)
        pub_cmd.publish(c)
        sent["/fish/kinematics"].append(k)
        sent["/fish/torque_cmd"].append(c)
        if i == 20:  # a topic that appears while recording
            pub_late = probe.create_publisher(String, "/fish/late", 10)
            assert ros.spin_until(lambda p=pub_late: p.get_subscription_count() == 2, 10.0)
        if pub_late is not None:
            s = String(data=f"late {i}")
            pub_late.publish(s)
            sent["/fish/late"].append(s)
        ros.spin_until(lambda: False, 0.01)
    total = sum(len(v) for v in sent.values()) + 1
    assert ros.spin_until(lambda: rec.writer.message_count >= total and len(wire["/fish/late"]) == 40, 10.0)
    rec.writer.close()

    got = {}
    for m in read_messages(tmp_path / "bag", decode=False):
        got.setdefault(m.topic, []).append(m.data)
    for topic, msgs in sent.items():
        assert got[topic] == wire[topic], topic
        assert [deserialize_message(b, types[topic]) for b in got[topic]] == msgs, topic
    assert deserialize_message(got["/fish/description"][0], String).data == "published before the recorder started"

    decoded = list(read_ros2_messages(str(rec.writer.file)))
    xs = [d.ros_msg.x for d in decoded if d.channel.topic == "/fish/kinematics"]
    assert xs == [float(i) for i in range(60)]
    with open(rec.writer.file, "rb") as f:
        summary = make_reader(f).get_summary()
    for schema in summary.schemas.values():
        assert schema.name in generate_dynamic(schema.name, schema.data.decode())
    info = bag_info(tmp_path / "bag")
    kin_qos = qos_list_from_yaml(info.topics["/fish/kinematics"].metadata["offered_qos_profiles"])
    assert [q.reliability for q in kin_qos] == ["best_effort"]
    desc_qos = qos_list_from_yaml(info.topics["/fish/description"].metadata["offered_qos_profiles"])
    assert [q.durability for q in desc_qos] == ["transient_local"]
    assert info.topics["/fish/kinematics"].metadata["topic_type_hash"].startswith("RIHS01_")
    assert "/rosout" not in info.topics and "/parameter_events" not in info.topics
    theirs = assert_rosbags_agrees(tmp_path / "bag")
    assert [m.x for topic, _, m in theirs if topic == "/fish/kinematics"] == [float(i) for i in range(60)]
    assert [m.data for topic, _, m in theirs if topic == "/fish/late"] == [f"late {i}" for i in range(20, 60)]


def test_topic_list_and_sim_time_log_times(ros, tmp_path):
    probe = ros.node("source")
    clock = probe.create_publisher(Clock, "/clock", 10)
    rec = _recorder(ros, tmp_path / "bag", topics=["/fish/torque_cmd"], use_sim_time=True)
    pub = probe.create_publisher(TorqueCommand, "/fish/torque_cmd", 10)
    other = probe.create_publisher(TorqueCommand, "/fish/other", 10)

    def at_100s():
        msg = Clock()
        msg.clock.sec = 100
        clock.publish(msg)
        return rec.get_clock().now().nanoseconds == 100_000_000_000 and pub.get_subscription_count() > 0

    assert ros.spin_until(at_100s, 10.0)
    for i in range(5):
        pub.publish(TorqueCommand(torque=float(i)))
        other.publish(TorqueCommand(torque=float(i)))
    assert ros.spin_until(lambda: rec.writer.message_count >= 5, 5.0)
    ros.spin_until(lambda: False, 0.2)
    rec.writer.close()
    msgs = list(read_messages(tmp_path / "bag"))
    assert {m.topic for m in msgs} == {"/fish/torque_cmd"}
    assert [m.log_time_ns for m in msgs] == [100_000_000_000] * 5
    assert [m.message.torque for m in msgs] == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert [m.torque for _, _, m in assert_rosbags_agrees(tmp_path / "bag")] == [0.0, 1.0, 2.0, 3.0, 4.0]


def test_a_best_effort_publisher_joining_a_reliable_topic_is_heard(ros, tmp_path):
    probe = ros.node("source")
    rec = _recorder(ros, tmp_path / "bag", discovery_period=0.05)
    reliable = probe.create_publisher(TorqueCommand, "/mix", 10)
    assert ros.spin_until(lambda: reliable.get_subscription_count() == 1, 10.0)
    assert rec.subs["/mix"][2] == "reliable"
    best_effort = probe.create_publisher(TorqueCommand, "/mix", qos_profile_sensor_data)
    # a reliable subscription cannot match it: the recorder must re-subscribe best effort
    assert ros.spin_until(lambda: rec.subs["/mix"][2] == "best_effort" and best_effort.get_subscription_count(), 10.0)
    assert ros.spin_until(lambda: reliable.get_subscription_count() == 1, 10.0)
    for i in range(5):
        best_effort.publish(TorqueCommand(torque=float(i)))
        reliable.publish(TorqueCommand(torque=100.0 + i))
        ros.spin_until(lambda: False, 0.01)
    assert ros.spin_until(lambda: rec.writer.message_count >= 10, 5.0)
    rec.writer.close()
    got = sorted(m.message.torque for m in read_messages(tmp_path / "bag"))
    assert got == [0.0, 1.0, 2.0, 3.0, 4.0, 100.0, 101.0, 102.0, 103.0, 104.0]


def test_the_probe_tells_a_sim_time_recorder_s_clock_from_its_recording_of_clock(ros, tmp_path):
    # With use_sim_time the recorder's own clock subscribes to /clock before any recording does: a
    # probe counting one subscription would call the recorder ready while /clock is not in the bag.
    probe = GraphProbe(context=ros.context)
    try:
        rec = _recorder(ros, tmp_path / "bag", topics=["/clock"], use_sim_time=True, discovery_period=0.5)
        assert ros.spin_until(lambda: probe.subscribed_by("recorder", ["/clock"]), 10.0)  # the clock's alone
        assert not probe.subscribed_by("recorder", ["/clock"], use_sim_time=True)
        assert "/clock" not in rec.subs
        pub = ros.node("source").create_publisher(Clock, "/clock", 10)
        assert ros.spin_until(lambda: probe.subscribed_by("recorder", ["/clock"], use_sim_time=True), 10.0)
        assert "/clock" in rec.subs and pub.get_subscription_count() == 2
    finally:
        probe.destroy()


def test_tf_and_tf_static_of_the_simulator_are_recorded_as_tf2_msgs(ros, tmp_path):
    from fish_sim.nodes.simulator import SimulatorNode

    sim = ros.add(
        SimulatorNode(
            context=ros.context,
            parameter_overrides=[Parameter("time_mode", value="lockstep"), Parameter("scenario", value="two_link_sleigh")],
        )
    )
    rec = _recorder(ros, tmp_path / "bag", topics=["/tf", "/tf_static"])
    assert ros.spin_until(lambda: sim.pub_tf.get_subscription_count() > 0 and rec.writer.message_count >= 1, 10.0)
    for _ in range(3):
        sim._on_torque(TorqueCommand(torque=0.1))
    assert ros.spin_until(lambda: rec.writer.message_count >= 4, 10.0)
    rec.writer.close()
    info = bag_info(tmp_path / "bag")
    assert info.topics["/tf"].type == "tf2_msgs/msg/TFMessage"
    assert info.topics["/tf_static"].type == "tf2_msgs/msg/TFMessage"
    msgs = [m for m in read_messages(tmp_path / "bag") if m.topic == "/tf"]
    frames = [(t.header.frame_id, t.child_frame_id) for t in msgs[-1].message.transforms]
    assert frames == [("odom", "base_link"), ("base_link", "head"), ("base_link", "tail")]
    theirs = [m for topic, _, m in assert_rosbags_agrees(tmp_path / "bag") if topic == "/tf"]
    assert [t.child_frame_id for t in theirs[-1].transforms] == ["base_link", "head", "tail"]
