"""The static transforms of the test car, serialized as ``tf2_msgs/msg/TFMessage``.

Frames (REP 105): ``base_link`` (FLU, at the car's mass centre) -> ``imu_link`` (the IMU mount,
from the scenario's ``imu.mount_*_m``), ``base_link`` -> ``gnss_link`` (the antenna) and, when
the car carries one, ``base_link`` -> ``anemometer_link`` (the roof anemometer's head, from
``anemometer.mount_*_m``): :func:`sensor_transforms`, the one list that the simulator's live
``/tf_static`` and the recorder's bag share. ``map`` -> ``odom`` -> ``base_link`` moves with
the car: the simulator's ``/tf``, not a static transform. The bag's copy is built and
CDR-serialized with rosbags' Jazzy type store (:func:`tf_static_cdr`), the same bytes as
rclpy's for the vendored ``tf2_msgs`` (``ros2_pkgs/tf2_msgs``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from vbi_ros import names
from vbi_ros.bag.definitions import jazzy_typestore

TF_STATIC_TYPE = "tf2_msgs/msg/TFMessage"
NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class StaticTransform:
    """A fixed offset of ``child`` in ``parent`` (translation in m, no rotation)."""

    parent: str
    child: str
    x_m: float
    y_m: float
    z_m: float


def sensor_transforms(
    scenario: Any, *, gnss_m: Sequence[float] = (0.0, 0.0, 0.0)
) -> list[StaticTransform]:
    """The car's sensor frames in ``base_link``: the IMU and anemometer mounts of ``scenario``
    (a :class:`sim_core.scenario.Scenario`; the anemometer only if it has an enabled one) and
    the GNSS antenna at ``gnss_m`` (x, y, z) m (the simulated fix is the mass centre's: 0)."""
    imu = scenario.imu
    transforms = [
        StaticTransform(
            names.BASE_FRAME, names.IMU_FRAME, imu.mount_x_m, imu.mount_y_m, imu.mount_z_m
        ),
        StaticTransform(names.BASE_FRAME, names.GNSS_FRAME, *(float(v) for v in gnss_m)),
    ]
    anemometer = getattr(scenario, "anemometer", None)
    if anemometer is not None and anemometer.enabled:
        x, y, z = anemometer.mount_m
        transforms.append(StaticTransform(names.BASE_FRAME, names.ANEMOMETER_FRAME, x, y, z))
    return transforms


def tf_static_cdr(transforms: Sequence[StaticTransform], stamp_ns: int) -> bytes:
    """The CDR bytes of one TFMessage holding ``transforms``, stamped ``stamp_ns``."""
    store = jazzy_typestore()
    types = store.types
    time = types["builtin_interfaces/msg/Time"](
        sec=stamp_ns // NS_PER_S, nanosec=stamp_ns % NS_PER_S
    )
    items = []
    for t in transforms:
        header = types["std_msgs/msg/Header"](stamp=time, frame_id=t.parent)
        transform = types["geometry_msgs/msg/Transform"](
            translation=types["geometry_msgs/msg/Vector3"](x=t.x_m, y=t.y_m, z=t.z_m),
            rotation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        )
        items.append(
            types["geometry_msgs/msg/TransformStamped"](
                header=header, child_frame_id=t.child, transform=transform
            )
        )
    message = types[TF_STATIC_TYPE](transforms=items)
    return bytes(store.serialize_cdr(message, TF_STATIC_TYPE))
