"""Replay: a recorded run played back through a node reproduces that node's recorded outputs."""

import pytest
from bringup_helpers import kinematics, write_chunked_bag
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from fish_bringup.nodes.player import PlayerNode
from fish_bringup.nodes.recorder import RecorderNode
from fish_bringup.player import Timeline, parse_remaps, plan_topics
from fish_bringup.reader import read_messages
from fish_msgs.msg import BodyKinematics, TorqueCommand


class DampingController(Node):
    """A stand-in controller: torque = -2 omega + 0.1 x, stamped with its input's stamp."""

    def __init__(self, context, prefix: str):
        super().__init__(f"controller_{prefix.strip('/')}", context=context)
        self.pub = self.create_publisher(TorqueCommand, f"{prefix}/torque_cmd", 100)
        # best effort like the sensor-data profile, with a history deep enough for a busy test machine
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.create_subscription(BodyKinematics, f"{prefix}/kinematics", self.on_kin, qos)

    def on_kin(self, k: BodyKinematics) -> None:
        cmd = TorqueCommand(torque=-2.0 * k.omega + 0.1 * k.x)
        cmd.header = k.header
        self.pub.publish(cmd)


def _player(ros, bag, **params):
    overrides = [Parameter("bag", value=str(bag)), Parameter("start_delay", value=0.0)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return ros.add(PlayerNode(context=ros.context, parameter_overrides=overrides))


def test_replay_through_a_node_reproduces_its_recorded_outputs(ros, tmp_path):
    # 1. record a live run: a source of kinematics, the controller, and the recorder
    ros.add(DampingController(ros.context, "/fish"))
    rec = ros.add(
        RecorderNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("output", value=str(tmp_path / "run")),
                Parameter("topics", value=["/fish/kinematics", "/fish/torque_cmd"]),
            ],
        )
    )
    src = ros.node("source").create_publisher(BodyKinematics, "/fish/kinematics", qos_profile_sensor_data)
    assert ros.spin_until(lambda: src.get_subscription_count() == 2 and len(rec.subs) == 2, 10.0)
    for i in range(50):
        src.publish(kinematics(i))
        ros.spin_until(lambda: False, 0.01)
    assert ros.spin_until(lambda: rec.writer.message_count >= 100, 10.0)
    rec.writer.close()
    recorded = [m.data for m in read_messages(tmp_path / "run", ["/fish/torque_cmd"], decode=False)]
    assert len(recorded) == 50

    # 2. play the inputs only, renamed, through a fresh controller; collect what it says
    replay = ros.add(DampingController(ros.context, "/replay"))
    outputs, clock = [], []
    probe = ros.node("probe")
    probe.create_subscription(TorqueCommand, "/replay/torque_cmd", outputs.append, 100, raw=True)
    probe.create_subscription(Clock, "/clock", clock.append, 10)
    assert ros.spin_until(lambda: replay.pub.get_subscription_count() == 1, 10.0)
    player = _player(
        ros,
        tmp_path / "run",
        topics=["/fish/kinematics"],
        remap=["/fish/kinematics:=/replay/kinematics"],
        rate=2.0,
        wait_for_subscribers=True,
    )
    assert [(p.source, p.output) for p in player.plans] == [("/fish/kinematics", "/replay/kinematics")]
    assert ros.spin_until(lambda: player.done and len(outputs) >= 50, 20.0)
    ros.spin_until(lambda: False, 0.2)
    assert player.published == 50
    # the same commands in the same order, field for field (CDR padding bytes are not deterministic)
    decode = lambda blobs: [deserialize_message(b, TorqueCommand) for b in blobs]  # noqa: E731
    assert decode(outputs) == decode(recorded)
    assert len({m.header.stamp.nanosec for m in decode(outputs)}) == 50
    # /clock follows the bag's log time up to its last input message
    last_in = [m.log_time_ns for m in read_messages(tmp_path / "run", ["/fish/kinematics"], decode=False)][-1]
    assert clock[-1].clock.sec * 1_000_000_000 + clock[-1].clock.nanosec == last_in


def test_loop_plays_the_bag_again(ros, tmp_path):
    write_chunked_bag(tmp_path / "bag", chunks=1, per_chunk=6)
    got = []
    ros.node("probe").create_subscription(TorqueCommand, "/fish/torque_cmd", got.append, 100)
    player = _player(ros, tmp_path / "bag", loop=True, rate=100.0, wait_for_subscribers=True, exclude=["/fish/kin*"])
    assert ros.spin_until(lambda: len(got) >= 9, 10.0)
    assert player.loops >= 2
    assert [m.torque for m in got[:6]] == pytest.approx([0.1, 0.3, 0.5, 0.1, 0.3, 0.5])


def test_timeline_scales_log_time_by_the_rate():
    tl = Timeline(rate=2.0)
    tl.start(bag_start_ns=5_000_000_000, wall_now=100.0)
    assert tl.due(5_000_000_000) == 100.0
    assert tl.due(7_000_000_000) == pytest.approx(101.0)
    assert tl.bag_time(101.0) == 7_000_000_000
    with pytest.raises(ValueError):
        Timeline(rate=0.0)


def test_topic_plans_filter_remap_and_drop_recorded_clock():
    q_best = "- {history: keep_last, depth: 5, reliability: best_effort, durability: volatile}\n"
    topics = {
        "/clock": ("rosgraph_msgs/msg/Clock", {}),
        "/fish/kinematics": ("fish_msgs/msg/BodyKinematics", {"offered_qos_profiles": q_best}),
        "/fish/odom": ("nav_msgs/msg/Odometry", {}),
    }
    plans = plan_topics(
        topics, include=["/fish/*"], exclude=["/fish/odom"], remaps=parse_remaps(["/fish/kinematics:=/k"])
    )
    assert [(p.source, p.output, p.qos.reliability) for p in plans] == [("/fish/kinematics", "/k", "best_effort")]
    assert [p.source for p in plan_topics(topics, publish_clock=False)] == ["/clock", "/fish/kinematics", "/fish/odom"]
    assert plan_topics(topics)[1].qos.reliability == "reliable"  # no recorded QoS: keep_last 10 reliable
    with pytest.raises(ValueError, match="from:=to"):
        parse_remaps(["/a=/b"])
