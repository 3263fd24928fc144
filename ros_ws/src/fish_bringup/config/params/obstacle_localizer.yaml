/fish/koopman_localizer:
  ros__parameters:
    use_sim_time: true
