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
