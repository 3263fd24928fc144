"""ROS 2 launch file of the same graphs `bringup` starts, for systems that have launch_ros.

    ros2 launch fish_bringup graph.launch.py config:=demo        # or wake_tunnel, obstacle, a path
    ros2 launch fish_bringup graph.launch.py config:=demo record:=out/bags/run1

The nodes, parameter files, parameters and remappings come from the YAML graph config through
fish_bringup.graph_config, so this file and `ros2 run fish_bringup bringup <config>` cannot
drift apart. (Not testable in the wheel environment: launch is not published as wheels.)
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from fish_bringup.graph_config import load_graph


def _nodes(context, *args, **kwargs):
    config = load_graph(LaunchConfiguration("config").perform(context))
    actions = []
    for spec in config.nodes:
        parameters = []
        if spec.parameters_file is not None:
            parameters.append(str(spec.parameters_file))
        overrides = dict(spec.parameters)
        if (spec.package, spec.executable) == ("fish_sim", "simulator"):
            # Nothing here calls the pause service the way bringup does: start running instead.
            overrides["start_paused"] = False
        if overrides:
            parameters.append(overrides)
        actions.append(
            Node(
                package=spec.package,
                executable=spec.executable,
                name=spec.node_name,
                namespace=spec.namespace,
                parameters=parameters,
                remappings=list(spec.remappings.items()),
                arguments=list(spec.arguments),
                output="screen",
                emulate_tty=True,
                on_exit=None,
            )
        )
    record = LaunchConfiguration("record").perform(context)
    if record:
        params = {"output": record, "use_sim_time": "/clock" in config.expect_topics}
        if config.record.get("topics"):
            params["topics"] = list(config.record["topics"])
        actions.append(Node(package="fish_bringup", executable="recorder", parameters=[params], output="screen"))
    return actions


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument("config", default_value="demo", description="graph config name or path"),
            DeclareLaunchArgument("record", default_value="", description="bag folder to record into ('' = none)"),
            OpaqueFunction(function=_nodes),
        ]
    )
