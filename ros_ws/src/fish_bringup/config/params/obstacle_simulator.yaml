/fish/simulator:
  ros__parameters:
    scenario: obstacle
    real_time_factor: 1.0
