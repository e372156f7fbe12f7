"""Every message <-> numpy and frame conversion of the node graph, in one place.

Time crosses boundaries as integer nanoseconds. Frames follow REP 103/105: ``map`` is ENU,
bodies are FLU. Orientation quaternions are (x, y, z, w) as in geometry_msgs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Odometry
from numpy.typing import ArrayLike, NDArray
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus, PointCloud2, PointField
from vbi_interfaces.msg import ModalFrequencies, ModalMode, WindField

from vbi_ros import names

NS_PER_S = 1_000_000_000

MODE_KINDS: dict[str, int] = {
    "other": ModalMode.KIND_OTHER,
    "vertical": ModalMode.KIND_VERTICAL,
    "lateral": ModalMode.KIND_LATERAL,
    "torsional": ModalMode.KIND_TORSIONAL,
    "longitudinal": ModalMode.KIND_LONGITUDINAL,
    "pylon": ModalMode.KIND_PYLON,
    "cable": ModalMode.KIND_CABLE,
}
KIND_NAMES: dict[int, str] = {value: key for key, value in MODE_KINDS.items()}


def seconds_to_ns(t_s: float) -> int:
    """Seconds to integer nanoseconds, rounded to the nearest (the graph's time unit)."""
    return round(t_s * NS_PER_S)


def ns_to_time(t_ns: int) -> Time:
    """Integer nanoseconds to ``builtin_interfaces/Time``."""
    if t_ns < 0:
        raise ValueError(f"negative time {t_ns} ns has no builtin_interfaces/Time form")
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def time_to_ns(stamp: Time) -> int:
    """``builtin_interfaces/Time`` to integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def clock_message(t_ns: int) -> Clock:
    """The ``/clock`` message for sim time ``t_ns``."""
    return Clock(clock=ns_to_time(t_ns))


def quaternion_from_rpy(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Quaternion:
    """Quaternion of intrinsic Z-Y-X (yaw, pitch, roll) Euler angles, REP 103."""
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    return Quaternion(
        x=sr * cp * cy - cr * sp * sy,
        y=cr * sp * cy + sr * cp * sy,
        z=cr * cp * sy - sr * sp * cy,
        w=cr * cp * cy + sr * sp * sy,
    )


def rpy_from_quaternion(q: Quaternion) -> tuple[float, float, float]:
    """Inverse of :func:`quaternion_from_rpy` (roll, pitch, yaw in rad)."""
    roll = math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x**2 + q.y**2))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (q.w * q.y - q.z * q.x))))
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y**2 + q.z**2))
    return roll, pitch, yaw


def imu_message(
    t_ns: int,
    specific_force_mps2: ArrayLike,
    angular_velocity_rps: ArrayLike,
    *,
    accel_variance_m2ps4: float,
    gyro_variance_r2ps2: float,
    frame_id: str = names.IMU_FRAME,
) -> Imu:
    """A raw IMU sample (REP 145): specific force with gravity, rate; no orientation.

    ``orientation_covariance[0] = -1`` marks the orientation as not provided (REP 145);
    the other covariances are diagonal from the sensor model's white-noise variance.
    """
    msg = Imu()
    msg.header.stamp = ns_to_time(t_ns)
    msg.header.frame_id = frame_id
    f = np.asarray(specific_force_mps2, dtype=float)
    w = np.asarray(angular_velocity_rps, dtype=float)
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = map(float, f)
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = map(float, w)
    msg.orientation_covariance[0] = -1.0
    for i in range(3):
        msg.linear_acceleration_covariance[4 * i] = accel_variance_m2ps4
        msg.angular_velocity_covariance[4 * i] = gyro_variance_r2ps2
    return msg


def imu_arrays(msg: Imu) -> tuple[int, NDArray[np.float64], NDArray[np.float64]]:
    """(t_ns, specific force (3,), angular velocity (3,)) of an IMU message."""
    a, w = msg.linear_acceleration, msg.angular_velocity
    return (
        time_to_ns(msg.header.stamp),
        np.array([a.x, a.y, a.z]),
        np.array([w.x, w.y, w.z]),
    )


def odometry_message(
    t_ns: int,
    position_m: ArrayLike,
    velocity_mps: ArrayLike,
    *,
    roll_rad: float,
    pitch_rad: float,
    roll_rate_rps: float,
    pitch_rate_rps: float,
    yaw_rad: float = 0.0,
) -> Odometry:
    """Ground-truth odometry of the test car: pose in ``map``, twist in ``base_link``.

    The simulation knows the state exactly, so the covariances stay zero (REP 105: the
    pose of ``base_link`` in ``map``). ``velocity_mps`` is the body-axis velocity (FLU);
    with the small body angles of the model it is the map-axis one turned by the heading
    ``yaw_rad`` (0 driving toward +x, pi on a return pass; the error of neglecting roll and
    pitch is of the order of the angle, < 1e-2).
    """
    msg = Odometry()
    msg.header.stamp = ns_to_time(t_ns)
    msg.header.frame_id = names.MAP_FRAME
    msg.child_frame_id = names.BASE_FRAME
    p = np.asarray(position_m, dtype=float)
    v = np.asarray(velocity_mps, dtype=float)
    pose = msg.pose.pose
    pose.position.x, pose.position.y, pose.position.z = (float(c) for c in p)
    pose.orientation = quaternion_from_rpy(roll_rad, pitch_rad, yaw_rad)
    twist = msg.twist.twist
    twist.linear.x, twist.linear.y, twist.linear.z = (float(c) for c in v)
    twist.angular.x, twist.angular.y = float(roll_rate_rps), float(pitch_rate_rps)
    return msg


def navsatfix_message(
    t_ns: int,
    lla: ArrayLike,
    *,
    horizontal_sigma_m: float,
    vertical_sigma_m: float,
    frame_id: str = names.GNSS_FRAME,
) -> NavSatFix:
    """A GNSS fix (WGS84 degrees and ellipsoidal height) with a diagonal ENU covariance."""
    lat, lon, h = (float(v) for v in np.asarray(lla, dtype=float))
    msg = NavSatFix()
    msg.header.stamp = ns_to_time(t_ns)
    msg.header.frame_id = frame_id
    msg.status.status = NavSatStatus.STATUS_FIX
    msg.status.service = NavSatStatus.SERVICE_GPS
    msg.latitude, msg.longitude, msg.altitude = lat, lon, h
    msg.position_covariance[0] = msg.position_covariance[4] = horizontal_sigma_m**2
    msg.position_covariance[8] = vertical_sigma_m**2
    msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return msg


def wind_field_message(
    t_ns: int,
    x_m: ArrayLike,
    y_m: ArrayLike,
    z_m: ArrayLike,
    gust_map_mps: ArrayLike,
    *,
    mean_speed_mps: float,
    mean_direction_rad: float,
    reference_height_m: float,
) -> WindField:
    """A WindField at one instant; ``gust_map_mps`` is (N, 3) fluctuation in map axes."""
    msg = WindField()
    msg.header.stamp = ns_to_time(t_ns)
    msg.header.frame_id = names.MAP_FRAME
    velocity = np.asarray(gust_map_mps, dtype=float).reshape(-1, 3)
    msg.x_m = np.asarray(x_m, dtype=float).tolist()
    msg.y_m = np.asarray(y_m, dtype=float).tolist()
    msg.z_m = np.asarray(z_m, dtype=float).tolist()
    msg.u_mps = velocity[:, 0].tolist()
    msg.v_mps = velocity[:, 1].tolist()
    msg.w_mps = velocity[:, 2].tolist()
    msg.mean_speed_mps = float(mean_speed_mps)
    msg.mean_direction_rad = float(mean_direction_rad)
    msg.reference_height_m = float(reference_height_m)
    return msg


def wind_field_arrays(msg: WindField) -> tuple[int, NDArray[np.float64], NDArray[np.float64]]:
    """(t_ns, x_m (N,), fluctuation (N, 3) in map axes) of a WindField message."""
    velocity = np.column_stack(
        [np.asarray(msg.u_mps), np.asarray(msg.v_mps), np.asarray(msg.w_mps)]
    )
    return time_to_ns(msg.header.stamp), np.asarray(msg.x_m, dtype=float), velocity


def mean_wind_map(msg: WindField) -> NDArray[np.float64]:
    """The mean wind velocity (3,) in map axes of a WindField message."""
    c, s = math.cos(msg.mean_direction_rad), math.sin(msg.mean_direction_rad)
    return msg.mean_speed_mps * np.array([c, s, 0.0])


def wind_cloud_message(msg: WindField) -> PointCloud2:
    """The samples as a PointCloud2 with float32 fields x y z u v w, for viewers.

    Unlike the WindField, u v w here are the total velocity (mean + fluctuation), map axes,
    which is what a viewer colouring arrows wants.
    """
    n = len(msg.x_m)
    mean = mean_wind_map(msg)
    fields = [
        PointField(name=name, offset=4 * i, datatype=PointField.FLOAT32, count=1)
        for i, name in enumerate("xyzuvw")
    ]
    columns = [
        msg.x_m,
        msg.y_m,
        msg.z_m,
        np.asarray(msg.u_mps) + mean[0],
        np.asarray(msg.v_mps) + mean[1],
        np.asarray(msg.w_mps) + mean[2],
    ]
    data = np.column_stack(columns).astype("<f4") if n else np.zeros((0, 6), dtype="<f4")
    cloud = PointCloud2()
    cloud.header = msg.header
    cloud.height = 1
    cloud.width = n
    cloud.fields = fields
    cloud.is_bigendian = False
    cloud.point_step = 24
    cloud.row_step = 24 * n
    cloud.is_dense = True
    cloud.data = data.tobytes()
    return cloud


def modal_frequencies_message(
    t_ns: int,
    model: str,
    frequencies_hz: Sequence[float] | NDArray[np.float64],
    kinds: Sequence[str],
    damping_ratios: Sequence[float] | NDArray[np.float64],
) -> ModalFrequencies:
    """The bridge model's ground truth, modes numbered from 1 by increasing frequency."""
    msg = ModalFrequencies()
    msg.header.stamp = ns_to_time(t_ns)
    msg.header.frame_id = names.MAP_FRAME
    msg.model = model
    msg.modes = [
        ModalMode(
            index=i + 1,
            frequency_hz=float(f),
            kind=MODE_KINDS.get(kind, ModalMode.KIND_OTHER),
            damping_ratio=float(z),
        )
        for i, (f, kind, z) in enumerate(zip(frequencies_hz, kinds, damping_ratios, strict=True))
    ]
    return msg
