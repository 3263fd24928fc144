# pure_pursuit node (fish_control): guidance of §2.5.
# Use: ros2run fish_control pure_pursuit --ros-args --params-file <share>/fish_control/config/pure_pursuit.yaml
/**:
  ros__parameters:
    sight_horizon: 10.0     # d [body lengths] (§2.5)
    body_length: 1.0        # [m]; 1 for the dimensionless sleigh, the chord for the swimmer
    speeds: [1.0]           # target speeds [BL/s], piecewise constant along the path
    speed_breaks: [0.0]     # fractions of the path length where the next speed starts; [0.0] = one speed
    path_file: ""           # CSV x,y,speed or YAML points/speeds in BL; "" = the path topic
