# tau = cos t rather than sin t (phase pi/2): from rest, sin t leaves a mean yaw rate that the
# weak rotational damping of the low-speed surrogate takes minutes to remove (the body circles);
# cos t starts the gait with zero mean yaw rate, so the mean path is straight.
/fish/gait:
  ros__parameters:
    use_sim_time: true
    amplitude: 1.0
    frequency: 1.0
    phase: 1.5707963267948966
