# §4.2: a pitching foil upstream in a tunnel flow, a pinned body downstream; the wake
# classifier reads the body's kinematics. fish_sim's wake_tunnel scenario and fish_sensing's
# wake_classifier are still being written: node and parameter names follow design.md.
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
