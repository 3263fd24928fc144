"""The shipped Foxglove layout of the demo: generated, and naming only topics and fields that exist."""

import json
import re
from pathlib import Path

from fish_bringup.foxglove_layout import demo_layout, layout_json
from fish_bringup.nodes.ros_types import message_class

SHIPPED = Path(__file__).resolve().parents[2] / "ros_ws/src/fish_bringup/config/foxglove/demo_layout.json"
# What the demo graph publishes (simulator, pure_pursuit, dpg_policy) and the layout may name.
TYPES = {
    "/fish/kinematics": "fish_msgs/msg/BodyKinematics",
    "/fish/markers": "visualization_msgs/msg/MarkerArray",
    "/fish/trail": "nav_msgs/msg/Path",
    "/fish/pose": "geometry_msgs/msg/PoseStamped",
    "/fish/reference_path": "nav_msgs/msg/Path",
    "/fish/lateral_line": "fish_msgs/msg/LateralLine",
    "/fish/torque_cmd": "fish_msgs/msg/TorqueCommand",
    "/fish/pursuit": "fish_msgs/msg/PursuitTarget",
}


def _panels(node):
    if isinstance(node, dict):
        if node.get("type") == "panel":
            yield node
        for v in node.values():
            yield from _panels(v)
    elif isinstance(node, list):
        for v in node:
            yield from _panels(v)


def test_the_shipped_layout_is_the_generated_one():
    assert SHIPPED.read_text() == layout_json(demo_layout())


def test_the_layout_names_only_published_topics_and_existing_fields():
    panels = list(_panels(json.loads(SHIPPED.read_text())))
    kinds = sorted(p["panelType"] for p in panels)
    assert kinds == ["Plot"] * 4 + ["ThreeDee"]
    three_d = next(p for p in panels if p["panelType"] == "ThreeDee")
    assert three_d["config"]["followTf"] == "odom"
    assert {"/fish/markers", "/fish/trail", "/fish/reference_path"} <= set(three_d["config"]["topics"])
    assert set(three_d["config"]["topics"]) <= set(TYPES)
    paths = [s["value"] for p in panels if p["panelType"] == "Plot" for s in p["config"]["paths"]]
    assert {"/fish/kinematics.u", "/fish/kinematics.omega", "/fish/torque_cmd.torque"} <= set(paths)
    assert "/fish/lateral_line.pressure[9]" in paths and "/fish/pursuit.heading_error" in paths
    for path in paths:
        topic, field = re.fullmatch(r"(/[\w/]+)\.(\w+)(?:\[\d+\])?", path).groups()
        assert field in message_class(TYPES[topic]).get_fields_and_field_types(), path
