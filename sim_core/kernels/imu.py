"""The IMU's readings from the mount's kinematics (``sim_core.vehicle.imu``'s equations)."""

from __future__ import annotations

from typing import Any

import numpy as np

from sim_core.kernels._jit import kernel


@kernel
def imu_readings(
    g: float,
    acceleration: Any,
    attitude: Any,
    accel_bias: Any,
    gyro_bias: Any,
    accel_sigma: float,
    gyro_sigma: float,
    normals: Any,
    per_sample: bool,
) -> tuple[Any, Any, Any, Any]:
    """(specific force, angular rate, both without noise and bias), each (K, 3), from the
    mount's acceleration (K, 3), ``attitude`` (K, 4) = roll, pitch, roll rate, pitch rate,
    and 6 K standard normals: the force's (K, 3) first, then the rate's; with
    ``per_sample``, sample by sample (3 for the force, then 3 for the rate)."""
    k = acceleration.shape[0]
    force = acceleration.copy()
    rate = np.zeros((k, 3))
    noisy_force = np.empty((k, 3))
    noisy_rate = np.empty((k, 3))
    for i in range(k):
        force[i, 0] -= g * attitude[i, 1]
        force[i, 1] += g * attitude[i, 0]
        force[i, 2] += g
        rate[i, 0] = attitude[i, 2]
        rate[i, 1] = attitude[i, 3]
        at_force = 6 * i if per_sample else 3 * i
        at_rate = 6 * i + 3 if per_sample else 3 * k + 3 * i
        for j in range(3):
            noisy_force[i, j] = force[i, j] + accel_bias[j] + accel_sigma * normals[at_force + j]
            noisy_rate[i, j] = rate[i, j] + gyro_bias[j] + gyro_sigma * normals[at_rate + j]
    return noisy_force, noisy_rate, force, rate
