# Planar kinematics of the robot's body, as its drivers (or the simulator) estimate them.
# SI units. REP-103/105 frames: the pose is in the fixed frame named by header.frame_id
# (normally "odom"); velocities are in the body frame child_frame_id ("base_link": x forward,
# y left, z up). The reference point is the body's centre of mass unless the driver says
# otherwise in child_frame_id.

std_msgs/Header header        # stamp: time the state refers to; frame_id: fixed frame
string child_frame_id         # body frame of u, v, omega (e.g. "base_link")

# Pose in the fixed frame
float64 x                     # [m]
float64 y                     # [m]
float64 heading               # yaw of the body x axis, counter-clockwise from fixed x [rad]

# Velocity in the body frame
float64 u                     # forward velocity [m/s]
float64 v                     # lateral (leftward) velocity [m/s]
float64 omega                 # yaw rate [rad/s]

# Multi-link bodies (two-link sleigh, head with a passive tail), one entry per link from the
# head backwards. Empty for a single rigid body. Angles are yaw in the fixed frame.
string[] link_names
float64[] link_angles         # [rad]
float64[] link_rates          # [rad/s]

# Row-major 6x6 covariance of (x, y, heading, u, v, omega); all zero when unknown,
# first element -1 when the estimate is invalid (as sensor_msgs uses -1 for "no data").
float64[36] covariance
