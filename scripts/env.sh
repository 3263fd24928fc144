# Source this file to use the project: `source scripts/env.sh`.
# Activates .venv, points AMENT_PREFIX_PATH at the wheels (ros-on-pip.md, trap 1), sources
# the ros_ws overlay, and keeps DDS discovery on this machine.
_fish_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=/dev/null
source "$_fish_root/.venv/bin/activate"
if [ "${ROS_DISTRO:-}" != "jazzy" ] || [ -n "${FISH_ROS_FROM_WHEELS:-}" ]; then
  _fish_prefix="$("$_fish_root/.venv/bin/python" -c 'import sys; print(sys.prefix)')"
  case ":${AMENT_PREFIX_PATH:-}:" in
    *":$_fish_prefix:"*) ;;
    *) export AMENT_PREFIX_PATH="$_fish_prefix${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
  esac
  export ROS_DISTRO=jazzy ROS_VERSION=2 ROS_PYTHON_VERSION=3 FISH_ROS_FROM_WHEELS=1
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export PATH="$_fish_root/bin:$PATH"
if [ "${1:-}" != "--no-overlay" ] && [ -f "$_fish_root/ros_ws/install/setup.bash" ]; then
  # colcon's setup scripts read unset variables; relax nounset while sourcing them.
  _fish_u=$-; set +u
  # shellcheck source=/dev/null
  source "$_fish_root/ros_ws/install/setup.bash"
  case $_fish_u in *u*) set -u ;; esac
fi
unset _fish_root _fish_prefix _fish_u
