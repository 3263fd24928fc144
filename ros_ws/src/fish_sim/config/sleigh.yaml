# Scenario `sleigh`: the Chaplygin sleigh surrogate of §2.3.1, driven by /fish/torque_cmd.
# Use: ros2 run fish_sim simulator --ros-args --params-file <share>/fish_sim/config/sleigh.yaml
/**:
  ros__parameters:
    scenario: sleigh
    sleigh:
      preset: low_speed     # §2.4: low_speed (u0 = 0.606) or high_speed (u0 = 1.90)
      dt: 0.01              # integration step [s]
