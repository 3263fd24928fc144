/fish/wake_classifier:
  ros__parameters:
    use_sim_time: true
    data_case: head_and_tail   # coupled head and tail (two input branches, §4.1)
