# The default graph of `vbi launch`, as a launch_ros YAML description to start from:
#   vbi launch ros2_pkgs/vbi_ros/launch/kph_graph.launch.yaml --real-time-factor 0
#   vbi launch vbi_ros kph_graph.launch.yaml window_s:=20.0     (from an install)
#   ros2 launch vbi_ros kph_graph.launch.yaml                    (a ROS install with launch_ros)
# `vbi launch` adds the scenario and seed of its --preset/--scenario/--seed to every node
# (before these parameters, so a value here wins), and --real-time-factor and --duration to
# the simulator (after them). The run ends when the simulator ends (on_exit: shutdown).
launch:
  - arg: {name: window_s, default: "30.0", description: "estimator window length [s]"}
  - arg: {name: hop_s, default: "1.0", description: "time between two estimates [s]"}
  - node:
      pkg: vbi_ros
      exec: wind_node
      name: wind
      output: screen
      param:
        - {name: lookahead_s, value: 5.0}
  - node:
      pkg: vbi_ros
      exec: simulator_node
      name: simulator
      output: screen
      on_exit: shutdown
      param:
        - {name: odometry_every, value: 4}
        - {name: gnss_rate_hz, value: 10.0}
  - node:
      pkg: vbi_ros
      exec: estimator_node
      name: estimator
      output: screen
      param:
        - {name: window_s, value: $(var window_s)}
        - {name: hop_s, value: $(var hop_s)}
