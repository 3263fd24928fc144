# Command for the internal actuator (reaction wheel): torque it applies to the body about z.
std_msgs/Header header   # stamp: time the command was computed
float64 torque           # [N m], positive counter-clockwise (turns the nose left)
