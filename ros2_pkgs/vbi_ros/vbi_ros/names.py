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
TF_STATIC = "/tf_static"

# Frames: map is ENU with its origin at the side-span abutment on the deck axis, x along the
# deck; base_link is FLU on the test car; imu_link sits at the IMU mount; gnss_link at the antenna.
MAP_FRAME = "map"
BASE_FRAME = "base_link"
IMU_FRAME = "imu_link"
GNSS_FRAME = "gnss_link"
