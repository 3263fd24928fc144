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


def test_the_trajectory_plot_overlays_the_reference_path_from_the_bag(tmp_path):
    from nav_msgs.msg import Path as PathMsg

    from fish_bringup.run_summary import trajectory_figure
    from fish_control.nodes.pure_pursuit import path_message

    _straight_run(tmp_path / "bag")
    ref = [(x, 0.2 * x) for x in range(0, 8)]
    with BagWriter(tmp_path / "bag2") as w:
        pid = w.add_topic("/fish/reference_path", "nav_msgs/msg/Path", [QosSpec(durability="transient_local")])
        w.write(pid, serialize_message(path_message(ref, "odom", PathMsg().header.stamp)), 0)
        kin = w.add_topic("/fish/kinematics", "fish_msgs/msg/BodyKinematics", [QosSpec()])
        for i in range(20):
            k = BodyKinematics(x=0.25 * i, y=0.05 * i)
            k.header.stamp.sec = i
            w.write(kin, serialize_message(k), i * 10**9)
    run = load_run(tmp_path / "bag2")
    assert run.reference.tolist() == [list(p) for p in ref]
    lines = {line.get_label(): line for line in trajectory_figure(run).axes[0].get_lines()}
    drawn = lines["reference path"].get_xydata()
    assert len(drawn) >= 2 and all(abs(y - 0.2 * x) < 1e-12 for x, y in drawn)
    assert "body" in lines
    assert not len(load_run(tmp_path / "bag").reference)  # a run without one: no overlay, no error
    assert "reference path" not in {ln.get_label() for ln in trajectory_figure(load_run(tmp_path / "bag")).axes[0].get_lines()}
