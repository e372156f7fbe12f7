"""QoS profiles of the node graph: their one home.

Sensor streams: a real sensor publishes best effort (the sensor-data profile, REP 2003), and any
subscriber of ours that only watches (a viewer, the wind cloud) asks for :data:`SENSOR`. But the
simulator runs faster than real time and its streams must arrive whole, so that a bag and the
live estimate are the same whatever the machine's load (best effort lost a quarter of the IMU
samples of an as-fast-as-possible run on a busy two-core machine). So the simulator *offers*
:data:`SENSOR_PUBLISHER` (reliable, deep keep-last): a best-effort sensor-data subscriber still
matches it (ROS 2 QoS compatibility: reliable offered satisfies best effort requested), while
the estimator and the recorder ask for :data:`SENSOR_LOSSLESS` and get every sample. Results and
the wind field are reliable, because the simulator must not miss a wind sample and the estimate
is what a user acts on; the modal ground truth is latched (transient local) so that late joiners
and the recorder get it.
"""

from __future__ import annotations

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

# Sensor streams: the sensor-data profile (best effort, volatile, keep last), but with a deep
# history instead of its depth of 5, so that an as-fast-as-possible run (thousands of samples
# per wall second) loses nothing while the subscribers keep up on average. A live run at real
# time never comes near the depth.
SENSOR = QoSProfile(
    history=qos_profile_sensor_data.history,
    depth=1000,
    reliability=qos_profile_sensor_data.reliability,
    durability=qos_profile_sensor_data.durability,
)

# The simulator's vehicle streams: reliable with a deep history (about 50 s of IMU at 200 Hz);
# compatible with best-effort subscribers (see the module docstring).
SENSOR_PUBLISHER = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# Consumers that must see every sample (estimator, recorder, tests): the same profile.
SENSOR_LOSSLESS = SENSOR_PUBLISHER

RELIABLE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

# /bridge/markers: latched (a late viewer gets the scene) but published at a few Hz, so the
# writer keeps the last 50 (10 s of sim time at 5 Hz): a recorder that falls behind for a
# moment still gets every one (a writer history of one overwrites what it has not yet
# acknowledged, and the bag would differ from run to run). A late joiner receives those 50
# and keeps the last.
MARKERS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=50,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

# /clock: reliable so that every step reaches the nodes that pace on it (rosbag2's player and
# Gazebo use a reliable, keep-last clock too), with a history as deep as the IMU's, so that a
# recorder behind by a few wall seconds of an as-fast-as-possible run still gets every tick (with
# 1000, a run at factor 9 lost some 6 % of the ticks to a busy recorder). rclpy's time source
# subscribes best effort with depth 1 (seen in the graph), which matches this offer: a node's
# sim-time clock follows the newest tick and may skip some, which its timers tolerate.
CLOCK = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# /wind/field: reliable and transient local with a deep history, so that a simulator or recorder
# that joins late still receives the samples published ahead of /clock (the lookahead window).
WIND_FIELD = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=512,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
