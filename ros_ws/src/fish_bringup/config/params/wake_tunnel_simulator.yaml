/fish/simulator:
  ros__parameters:
    scenario: wake_tunnel
    real_time_factor: 1.0
