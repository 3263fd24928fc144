# §5.2: a plate upstream of a pinned foil at offset (b, d); the Koopman (DMD) localizer reads
# the lateral line (nodes and topics: docs/architecture.md).
name: obstacle
nodes:
  - name: simulator
    package: fish_sim
    executable: simulator
    parameters_file: params/obstacle_simulator.yaml
  - name: koopman_localizer
    package: fish_sensing
    executable: koopman_localizer
    parameters_file: params/obstacle_localizer.yaml
expect_topics: [/fish/lateral_line, /fish/obstacle, /clock]
record:
  topics: []
