"""Topic names and frame ids of the node graph: their one home (DESIGN.md, REP 105)."""

from __future__ import annotations

# Topics.
CLOCK = "/clock"
WIND_FIELD = "/wind/field"
WIND_FIELD_CLOUD = "/wind/field/cloud"
WIND_ANEMOMETER = "/wind/anemometer"
IMU = "/vehicle/imu/data_raw"
ODOMETRY = "/vehicle/odom"
GNSS_FIX = "/vehicle/gnss/fix"
BRIDGE_MODES = "/bridge/modes"
DIAGNOSTICS = "/diagnostics"
LATERAL_FREQUENCIES = "/estimator/lateral_frequencies"
SPECTRUM = "/estimator/spectrum"
# An estimator node on the vertical channel (channel:=vertical) publishes here instead.
VERTICAL_FREQUENCIES = "/estimator/vertical_frequencies"
VERTICAL_SPECTRUM = "/estimator/vertical_spectrum"
TF = "/tf"
TF_STATIC = "/tf_static"
# The bridge in 3D for viewers (visualization_msgs/MarkerArray, latched, map frame).
BRIDGE_MARKERS = "/bridge/markers"
# The test car drawn for viewers (visualization_msgs/MarkerArray, latched, base_link frame).
VEHICLE_MARKERS = "/vehicle/markers"
# The car's roof anemometer: relative air velocity, body axes (geometry_msgs/Vector3Stamped).
VEHICLE_ANEMOMETER = "/vehicle/anemometer"

# Frames: map is ENU with its origin at the side-span abutment on the deck axis, x along the
# deck; odom is map itself (a ground-truth simulator has no drift: /tf's map -> odom is the
# identity); base_link is FLU at the test car's mass centre; imu_link sits at the IMU mount;
# gnss_link at the antenna; anemometer_link at the roof anemometer's sensing head.
MAP_FRAME = "map"
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
IMU_FRAME = "imu_link"
GNSS_FRAME = "gnss_link"
ANEMOMETER_FRAME = "anemometer_link"
