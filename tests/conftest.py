"""Test-wide set-up: isolate DDS traffic and make the package libraries importable.

Library tests import the plain-Python libraries straight from the source tree, so they run
without a colcon build; ROS tests need the workspace overlay (``make test`` sources it).
"""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("fish_sim", "fish_control", "fish_sensing", "fish_bringup"):
    src = ROOT / "ros_ws" / "src" / pkg
    if str(src) not in sys.path:
        sys.path.insert(0, str(src))

# Every test run gets a DDS domain of its own and stays on loopback (ros-on-pip.md).
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
