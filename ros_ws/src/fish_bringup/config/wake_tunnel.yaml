# §4.2: a pitching foil upstream in a tunnel flow, the robot's head and passive tail pinned
# downstream; the wake classifier reads the head and tail angular velocities from the kinematics
# and publishes its estimate of T, A, u_inf and St on /fish/wake.
name: wake_tunnel
nodes:
  - name: simulator
    package: fish_sim
    executable: simulator
    parameters_file: params/wake_tunnel_simulator.yaml
  - name: wake_classifier
    package: fish_sensing
    executable: wake_classifier
    parameters_file: params/wake_tunnel_classifier.yaml
expect_topics: [/fish/kinematics, /fish/joint_states, /fish/wake, /clock]
record:
  topics: []
