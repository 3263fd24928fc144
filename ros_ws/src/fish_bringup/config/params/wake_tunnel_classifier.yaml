/fish/wake_classifier:
  ros__parameters:
    use_sim_time: true
