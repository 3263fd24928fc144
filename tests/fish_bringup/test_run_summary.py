"""Key figures and plots of a run, computed from its bag alone."""

import math

import pytest
from rclpy.serialization import serialize_message

from fish_bringup.bag import BagWriter
from fish_bringup.qos import QosSpec
from fish_bringup.run_summary import figures, load_run, plot_lateral_line, plot_trajectory
from fish_msgs.msg import BodyKinematics, LateralLine, TorqueCommand


def _straight_run(folder, speed=0.5, n=101, dt=0.1):
    with BagWriter(folder) as w:
        kin = w.add_topic("/fish/kinematics", "fish_msgs/msg/BodyKinematics", [QosSpec(reliability="best_effort")])
        cmd = w.add_topic("/fish/torque_cmd", "fish_msgs/msg/TorqueCommand", [QosSpec()])
        ll = w.add_topic("/fish/lateral_line", "fish_msgs/msg/LateralLine", [QosSpec(reliability="best_effort")])
        for i in range(n):
            t = i * dt
            k = BodyKinematics(x=speed * t, u=speed)
            k.header.stamp.sec, k.header.stamp.nanosec = int(t), int(round((t - int(t)) * 1e9))
            c = TorqueCommand(torque=math.sqrt(2.0) * (1 if i % 2 else -1))
            c.header.stamp = k.header.stamp
            p = LateralLine(pressure=[101325.0 + math.sin(t + j) for j in range(10)])
            p.header.stamp = k.header.stamp
            ns = int(round(t * 1e9))
            w.write(kin, serialize_message(k), ns)
            w.write(cmd, serialize_message(c), ns)
            w.write(ll, serialize_message(p), ns)


def test_figures_of_a_straight_run(tmp_path):
    _straight_run(tmp_path / "bag")
    run = load_run(tmp_path / "bag")
    assert run.counts == {"/fish/kinematics": 101, "/fish/torque_cmd": 101, "/fish/lateral_line": 101}
    fig = figures(run)
    assert fig.sim_time == pytest.approx(10.0)
    assert fig.mean_u == pytest.approx(0.5) and fig.path_speed == pytest.approx(0.5)
    assert fig.distance == pytest.approx(5.0) and fig.final_x == pytest.approx(5.0)
    assert fig.torque_rms == pytest.approx(math.sqrt(2.0))
    assert run.pressure.shape == (101, 10)
    for png in (plot_trajectory(run, tmp_path / "t.png"), plot_lateral_line(run, tmp_path / "p.png")):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_run_without_kinematics_is_refused(tmp_path):
    with BagWriter(tmp_path / "bag") as w:
        w.add_topic("/fish/kinematics", "fish_msgs/msg/BodyKinematics", [QosSpec()])
    with pytest.raises(ValueError, match="fewer than two"):
        figures(load_run(tmp_path / "bag"))
