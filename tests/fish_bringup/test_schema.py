"""ros2msg schemas: the raw .msg text with the dependency closure, as rosbag2 writes it."""

import pytest
from mcap_ros2._dynamic import generate_dynamic

from fish_bringup.mcap_schema import DELIMITER, SchemaError, field_types, ros2msg_schema, schema_name


def test_odometry_schema_has_each_dependency_once_depth_first_and_parses():
    text = ros2msg_schema("nav_msgs/msg/Odometry")
    deps = [line[5:] for line in text.splitlines() if line.startswith("MSG: ")]
    assert deps == [
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose",  # declared unqualified ("Pose pose"): package prefixed
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
        "geometry_msgs/TwistWithCovariance",
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3",
    ]
    assert f"\n{DELIMITER}\nMSG: std_msgs/Header\n" in text
    assert text.count(DELIMITER) == len(deps)
    assert all(len(line) == 80 for line in text.splitlines() if line.startswith("="))
    # comments of the raw .msg file are kept
    assert text.startswith("# This represents an estimate of a position and velocity")
    assert "nav_msgs/msg/Odometry" in generate_dynamic("nav_msgs/msg/Odometry", text)


def test_project_message_schema_parses():
    text = ros2msg_schema("fish_msgs/msg/LateralLine")
    assert [line for line in text.splitlines() if line.startswith("MSG: ")] == [
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
        "MSG: geometry_msgs/Point",
    ]
    generate_dynamic("fish_msgs/msg/LateralLine", text)


def test_field_types_skip_primitives_constants_arrays_and_bounds():
    msg = "# c\nint8 A=1\nstring<=5 s\nfloat64[3] f\nPoint[] pts  # comment\nstd_msgs/Header[<=2] h\nbool b\n"
    assert field_types(msg, "geometry_msgs") == [
        ("geometry_msgs/Point", "geometry_msgs/Point"),
        ("std_msgs/Header", "std_msgs/Header"),
    ]


def test_dependencies_shared_by_two_fields_appear_once():
    files = {("p", "A"): "p/B one\nB two\nq/C three\n", ("p", "B"): "q/C c\n", ("q", "C"): "int32 x\n"}
    text = ros2msg_schema("p/msg/A", lambda pkg, name: files[(pkg, name)])
    assert [line for line in text.splitlines() if line.startswith("MSG: ")] == ["MSG: p/B", "MSG: q/C"]


def test_missing_definitions_are_a_clear_error():
    with pytest.raises(SchemaError, match="not in the ament index"):
        ros2msg_schema("no_such_pkg/msg/Thing")
    with pytest.raises(SchemaError, match="expected pkg/msg/Type"):
        schema_name("Thing")
