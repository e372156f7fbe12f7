# The node graph, one container per node, on one bridge network. The containers find each other
# by DDS multicast (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET), as hosts on one subnet do.
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit --exit-code-from simulator
# The simulator ends after one crossing; --abort-on-container-exit then stops the other
# containers with SIGINT (stop_signal) and waits stop_grace_period, so the recorder closes its
# bag. The bag is in the volume "bags": docker compose -f docker/compose.yaml cp recorder:/bags out/
# Settings: ROS_DOMAIN_ID (default 0), VBI_PRESET (kph, yang2004), VBI_REAL_TIME_FACTOR (1.0 =
# live, 0.0 = as fast as possible), VBI_DURATION_S (0.0 = until the car has left the deck); the
# last two are ROS doubles: write 0.0, not 0; VBI_FOXGLOVE_HOST, VBI_FOXGLOVE_PORT (the foxglove
# service's address inside its container, 0.0.0.0:8765).
name: vbi

x-node: &node
  image: vbi:latest
  build:
    context: ..
    dockerfile: docker/Dockerfile
  networks: [ros]
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}
    ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
    # The 50 ms writer heartbeat that `vbi launch` gives its nodes (the image's copy of the
    # repository is /opt/vbi); set it to docker/fastdds_peers.xml's path for unicast peers.
    FASTRTPS_DEFAULT_PROFILES_FILE: ${FASTRTPS_DEFAULT_PROFILES_FILE:-/opt/vbi/ros2_pkgs/vbi_ros/vbi_ros/dds/fastdds_local.xml}
  stop_signal: SIGINT
  stop_grace_period: 20s
  restart: "no"

services:
  recorder:
    <<: *node
    entrypoint: [python, -m, vbi_ros.nodes.recorder_node]
    command: [--ros-args, -p, "scenario:=${VBI_PRESET:-kph}"]
    working_dir: /bags # the bag: /bags/vbi_bag_<date>
    volumes:
      - bags:/bags
    stop_grace_period: 60s # closing a long bag writes its summary and metadata.yaml

  wind:
    <<: *node
    entrypoint: [python, -m, vbi_ros.nodes.wind_node]
    command: [--ros-args, -p, "scenario:=${VBI_PRESET:-kph}"]

  estimator:
    <<: *node
    entrypoint: [python, -m, vbi_ros.nodes.estimator_node]
    command: [--ros-args, -p, "scenario:=${VBI_PRESET:-kph}"]

  estimator_vertical: # the same node on the IMU's vertical channel (vbi launch --vertical)
    <<: *node
    entrypoint: [python, -m, vbi_ros.nodes.estimator_node]
    command:
      - --ros-args
      - -r
      - __node:=estimator_vertical
      - -p
      - "scenario:=${VBI_PRESET:-kph}"
      - -p
      - channel:=vertical

  foxglove: # the graph served to Foxglove on ws://127.0.0.1:8765 of the host (vbi launch --foxglove)
    <<: *node
    entrypoint: [python, -m, vbi_ros.nodes.foxglove_node]
    # Inside its container it listens on every interface; the host publishes the port on its
    # loopback only.
    command:
      [--ros-args, -p, "host:=${VBI_FOXGLOVE_HOST:-0.0.0.0}", -p, "port:=${VBI_FOXGLOVE_PORT:-8765}"]
    ports: ["127.0.0.1:8765:8765"]

  simulator:
    <<: *node
    entrypoint: [python, -m, vbi_ros.nodes.simulator_node]
    # It waits for the subscribers `vbi launch --record --vertical` makes it wait for: the two
    # estimators' and the recorder's on the IMU and odometry, the recorder's on GNSS, /tf and
    # /bridge/markers, the lateral estimator's and the recorder's on /vehicle/anemometer, the
    # recorder's and the wind node's on /clock.
    command:
      - --ros-args
      - -p
      - "scenario:=${VBI_PRESET:-kph}"
      - -p
      - "real_time_factor:=${VBI_REAL_TIME_FACTOR:-1.0}"
      - -p
      - "duration_s:=${VBI_DURATION_S:-0.0}"
      - -p
      - min_imu_subscribers:=3
      - -p
      - min_gnss_subscribers:=1
      - -p
      - min_tf_subscribers:=1
      - -p
      - min_anemometer_subscribers:=2
      - -p
      - min_clock_subscribers:=2
      - -p
      - start_timeout_s:=120.0
    depends_on: [recorder, wind, estimator, estimator_vertical, foxglove]

networks:
  ros:
    driver: bridge

volumes:
  bags:
