# Ground truth of the running scenario, for evaluation only: a real robot has no such topic.
std_msgs/Header header
string scenario                   # e.g. "sleigh", "swim", "wake_tunnel", "obstacle"
uint64 seed                       # random seed of the run
string[] names                    # numeric scenario parameters (SI units, angles in rad unless named _deg)
float64[] values
string[] label_names              # categorical parameters, e.g. "body_case"
string[] label_values
