# tf2_msgs, the standard TF interfaces of ROS 2 (Jazzy), for environments without them: PyPI has
# no tf2_msgs wheel. scripts/setup.sh skips this package when a system ROS provides tf2_msgs, so
# the system's own package is used there. Same definitions as upstream, so the type hashes match
# and /tf interoperates with RViz, Foxglove and tf2 of other machines.
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TF2Error.msg"
  "msg/TFMessage.msg"
  "srv/FrameGraph.srv"
  "action/LookupTransform.action"
  DEPENDENCIES builtin_interfaces geometry_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
