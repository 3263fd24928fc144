"""The installed recorder as its own process: no loss under load, SIGTERM, kill -9 and recovery."""

import signal
import subprocess
import sys
import time

import pytest
from bringup_helpers import assert_rosbags_agrees
from rclpy.qos import QoSProfile

from fish_bringup.reader import BagError, bag_info, read_messages
from fish_bringup.recovery import recover
from fish_msgs.msg import TorqueCommand


def _start_recorder(output, topics, *params):
    cmd = [sys.executable, "-m", "fish_bringup.run", "fish_bringup", "recorder", "--ros-args"]
    cmd += ["-p", f"output:={output}", "-p", f"topics:=[{','.join(topics)}]", *params]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _wait_matched(ros, pubs, proc, timeout=30.0):
    ok = ros.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs) or proc.poll() is not None, timeout)
    assert ok and proc.poll() is None, proc.stdout.read() if proc.poll() is not None else "recorder never subscribed"


@pytest.fixture
def cleanup():
    procs = []
    yield procs
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_no_loss_three_publishers_at_300_hz_for_10_s(ros, tmp_path, cleanup):
    topics = ["/load/a", "/load/b", "/load/c"]
    rec = _start_recorder(tmp_path / "bag", topics)
    cleanup.append(rec)
    node = ros.node("load")
    pubs = [node.create_publisher(TorqueCommand, t, QoSProfile(depth=100)) for t in topics]
    _wait_matched(ros, pubs, rec)
    n, rate = 3000, 300.0
    start = time.monotonic()
    for i in range(n):
        for p in pubs:
            p.publish(TorqueCommand(torque=float(i)))
        delay = start + (i + 1) / rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    ros.spin_until(lambda: False, 1.0)  # let the last acknowledgements arrive
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=30) == 0
    counts = {t: [] for t in topics}
    for m in read_messages(tmp_path / "bag"):
        counts[m.topic].append(m.message.torque)
    for t in topics:
        assert counts[t] == [float(i) for i in range(n)], f"{t}: {len(counts[t])} of {n} recorded"
    theirs = assert_rosbags_agrees(tmp_path / "bag")
    assert [m.torque for topic, _, m in theirs if topic == "/load/b"] == [float(i) for i in range(n)]


def test_sigterm_finalizes_the_bag(ros, tmp_path, cleanup):
    rec = _start_recorder(tmp_path / "bag", ["/t"])
    cleanup.append(rec)
    pub = ros.node("p").create_publisher(TorqueCommand, "/t", 10)
    _wait_matched(ros, [pub], rec)
    for i in range(20):
        pub.publish(TorqueCommand(torque=float(i)))
    ros.spin_until(lambda: False, 0.5)
    rec.send_signal(signal.SIGTERM)
    assert rec.wait(timeout=30) == 0
    assert (tmp_path / "bag" / "metadata.yaml").is_file()
    assert bag_info(tmp_path / "bag").topics["/t"].count == 20
    assert len(assert_rosbags_agrees(tmp_path / "bag")) == 20


def test_kill_9_then_recovery_returns_every_completed_chunk(ros, tmp_path, cleanup):
    rec = _start_recorder(tmp_path / "bag", ["/t"], "-p", "max_chunk_interval:=0.2")
    cleanup.append(rec)
    pub = ros.node("p").create_publisher(TorqueCommand, "/t", 10)
    _wait_matched(ros, [pub], rec)
    for i in range(200):
        pub.publish(TorqueCommand(torque=float(i)))
        ros.spin_until(lambda: False, 0.005)
    # every message is now older than the chunk interval, so its chunk is complete on disk
    ros.spin_until(lambda: False, 1.0)
    rec.send_signal(signal.SIGKILL)
    rec.wait(timeout=10)
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    with pytest.raises(BagError, match="200 message"):
        bag_info(tmp_path / "bag")
    report, folder = recover(tmp_path / "bag")
    assert report.chunks_ok >= 2 and not report.complete
    assert [m.message.torque for m in read_messages(folder)] == [float(i) for i in range(200)]
    assert [m.torque for _, _, m in assert_rosbags_agrees(folder)] == [float(i) for i in range(200)]
