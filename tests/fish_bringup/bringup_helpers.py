"""Shared helpers of the fish_bringup tests: small bags written without DDS."""

from __future__ import annotations

from pathlib import Path

from rclpy.serialization import serialize_message

from fish_bringup.bag import BagWriter
from fish_bringup.qos import QosSpec
from fish_msgs.msg import BodyKinematics, TorqueCommand

KIN, CMD = "/fish/kinematics", "/fish/torque_cmd"


def kinematics(i: int) -> BodyKinematics:
    m = BodyKinematics()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(i * 20_000_000, 1_000_000_000)
    m.header.frame_id = "odom"
    m.x, m.y, m.omega = float(i), 0.5 * i, 0.01 * i
    m.link_names = ["head"]
    return m


def write_chunked_bag(folder: Path, chunks: int, per_chunk: int) -> list[list[tuple[str, bytes]]]:
    """A bag of `chunks` explicitly closed chunks of `per_chunk` messages, alternating two topics."""
    sent: list[list[tuple[str, bytes]]] = []
    with BagWriter(folder, chunk_size=1 << 24, max_chunk_interval=1e9) as w:
        ids = {
            KIN: w.add_topic(KIN, "fish_msgs/msg/BodyKinematics", [QosSpec(reliability="best_effort")]),
            CMD: w.add_topic(CMD, "fish_msgs/msg/TorqueCommand", [QosSpec()]),
        }
        n = 0
        for _ in range(chunks):
            chunk = []
            for _ in range(per_chunk):
                if n % 2 == 0:
                    topic, data = KIN, serialize_message(kinematics(n))
                else:
                    topic, data = CMD, serialize_message(TorqueCommand(torque=0.1 * n))
                w.write(ids[topic], data, 1_000 + n)
                chunk.append((topic, data))
                n += 1
            w.flush()
            sent.append(chunk)
    return sent


def rosbags_read(folder: Path) -> list[tuple[str, int, object]]:
    """(topic, log time ns, message) of every message as rosbags reads the bag folder.

    rosbags is an independent, pure-Python rosbag2 implementation: it opens the folder through its
    metadata.yaml as rosbag2 does, and decodes with types built from the bag's own ros2msg schemas
    (not from this workspace's packages), so a bag it reads is one rosbag2 tools can read.
    Meant for bags the recorder wrote: rclpy's serialize_message returns some messages with 8
    trailing bytes more than the wire carries (BodyKinematics with link names: 404 bytes, 396 on
    the wire), which rmw ignores but rosbags' strict CDR reader refuses.
    """
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    out = []
    with Reader(folder) as reader:
        types = {}
        for c in reader.connections:
            types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
        store.register(types)
        for c, t, raw in reader.messages():
            out.append((c.topic, t, store.deserialize_cdr(raw, c.msgtype)))
    return out


def assert_rosbags_agrees(folder: Path) -> list[tuple[str, int, object]]:
    """rosbags reads every message of the bag, with the topics and log times of our reader."""
    from fish_bringup.reader import read_messages

    theirs = rosbags_read(folder)
    ours = [(m.log_time_ns, m.topic) for m in read_messages(folder, decode=False)]
    assert sorted((t, topic) for topic, t, _ in theirs) == sorted(ours)  # same log times; ties in any order
    return theirs
