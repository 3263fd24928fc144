"""A recorded lateral-line bag replayed through koopman_localizer reproduces the offline estimates.

The bag holds SYNTHETIC lateral-line samples (test_obstacle_synthetic.py) written with the
project's MCAP writer and is played by fish_bringup's player node into a fresh localizer.
"""

import numpy as np
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from test_koopman_localizer import lateral_line_msg, make_node, model_file, stream  # noqa: F401

from fish_bringup.bag import BagWriter
from fish_bringup.nodes.player import PlayerNode
from fish_bringup.qos import QosSpec
from fish_msgs.msg import ObstacleEstimate
from fish_sensing.koopman import estimators as oe


def test_replayed_bag_reproduces_the_offline_estimates(ros, model_file, tmp_path):  # noqa: F811
    data = stream(b=7.4, d=0.8, seed=5, samples=260)
    with BagWriter(tmp_path / "run") as w:
        cid = w.add_topic("/fish/lateral_line", "fish_msgs/msg/LateralLine", [QosSpec(reliability="best_effort")])
        for t, p, amb in data:
            w.write(cid, serialize_message(lateral_line_msg(t, p, amb)), int(round(t * 1e9)))

    node = make_node(ros, model_file, rate=4.0)
    got = []
    ros.node("probe").create_subscription(ObstacleEstimate, "/fish/obstacle", got.append, 100)
    overrides = [
        Parameter("bag", value=str(tmp_path / "run")),
        Parameter("start_delay", value=0.0),
        Parameter("rate", value=10.0),
        Parameter("wait_for_subscribers", value=True),
        Parameter("publish_clock", value=False),
    ]
    player = ros.add(PlayerNode(context=ros.context, parameter_overrides=overrides))
    assert ros.spin_until(lambda: player.done and node.stats["received"] == len(data), 30.0)
    ros.spin_until(lambda: False, 0.2)
    assert node.stats["refused"] == 0
    # Without drops: estimates at samples 149, 159, ..., 259 (every 0.25 s of message time).
    assert len(got) >= 8 and node.stats["published"] == len(got)
    est = oe.ObstacleEstimator.load(model_file)
    gauge = np.array([p - amb for _, p, amb in data])
    times = np.array([t for t, _, _ in data])
    for msg in got:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        last = int(np.argmin(np.abs(times - t)))
        assert abs(times[last] - t) < 1e-6 and last >= 149
        offline = est.predict(gauge[last - 149 : last + 1].T[None])[0]
        np.testing.assert_allclose([msg.b, msg.d], offline, rtol=1e-6, atol=1e-6)
    if node.localizer.restarts == 0:
        assert len(got) == 12
