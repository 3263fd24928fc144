# A small graph for bring-up tests and quick looks: the Chaplygin-sleigh simulator and the open-loop gait.
name: sleigh_gait
description: sleigh simulator + open-loop gait, simulator started paused (bringup and the demo start the clock once the graph is up)
nodes:
  - name: simulator
    package: fish_sim
    executable: simulator
    parameters_file: pkg://fish_sim/config/sleigh.yaml   # the scenario file of fish_sim
    parameters:
      real_time_factor: 5.0         # 60 s of simulated time in 12 s of wall time
      start_paused: true        # bringup and the demo call /fish/pause (data=false) once the gait is connected
  - name: gait
    package: fish_sim
    executable: gait
    parameters_file: params/demo_gait.yaml
expect_topics: [/fish/kinematics, /fish/odom, /fish/torque_cmd, /clock]
record:
  topics: []                    # every topic
