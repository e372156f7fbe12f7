"""Strapdown IMU on the test car (REP 145 conventions).

Specific force in the IMU (body FLU) frame, gravity included: ``f = R^T (a - g)`` with
``g = (0, 0, -9.80665)`` m/s^2 in the map frame; with small roll ``phi`` and pitch
``theta``, ``R^T v ~ v - alpha x v``, ``alpha = (phi, theta, 0)``, so

    f = (a_x - g theta, a_y + g phi, a_z + g),

where ``a`` is the kinematic acceleration of the mount point. A car at rest reads
``(0, 0, +g)``. The angular rate is ``(phi', theta', 0)`` (no yaw DOF).

Noise: white, with one-sided density ``N`` (unit/sqrt(Hz)) over the output bandwidth
``rate/2``: sample sigma ``N sqrt(rate / 2)``; plus a constant turn-on bias per axis drawn
once. Defaults follow a Bosch BMI088 (see :class:`~sim_core.vehicle.config.ImuConfig`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sim_core.kernels import imu as imu_kernels
from sim_core.vehicle.config import G_MPS2, ImuConfig
from sim_core.vehicle.errors import VehicleError

# Standard normals drawn ahead at a time for the white noise.
_NOISE_BLOCK = 1024


@dataclass(frozen=True)
class ImuSamples:
    """IMU outputs over K samples.

    Attributes:
        specific_force_mps2: (K, 3) FLU, with gravity, noise and bias.
        angular_velocity_rps: (K, 3) FLU, with noise and bias.
        specific_force_clean_mps2: (K, 3) the same without noise and bias.
        angular_velocity_clean_rps: (K, 3) the same without noise and bias.
    """

    specific_force_mps2: NDArray[np.float64]
    angular_velocity_rps: NDArray[np.float64]
    specific_force_clean_mps2: NDArray[np.float64]
    angular_velocity_clean_rps: NDArray[np.float64]


class ImuModel:
    """Noise and bias of one IMU, drawn from a seeded generator.

    Args:
        config: rate, mount point and noise grade.
        rng: seeded generator; the biases are drawn at construction, the white noise at
            each :meth:`measure` call, in call order (the standard normals are drawn
            ahead, ``_NOISE_BLOCK`` at a time, and used in the same order: the readings
            are those of drawing them call by call).
    """

    def __init__(self, config: ImuConfig, rng: np.random.Generator) -> None:
        self.config = config
        self._rng = rng
        self.accel_bias_mps2 = rng.normal(0.0, config.accel_bias_sigma_mps2, 3)
        self.gyro_bias_rps = rng.normal(0.0, config.gyro_bias_sigma_rps, 3)
        bandwidth = 0.5 * config.rate_hz
        self.accel_sigma_mps2 = config.accel_noise_density * np.sqrt(bandwidth)
        self.gyro_sigma_rps = config.gyro_noise_density * np.sqrt(bandwidth)
        self._normals = np.zeros(0)
        self._next_normal = 0

    def _standard_normals(self, count: int) -> NDArray[np.float64]:
        """The next ``count`` standard normals of the generator's stream (drawn ahead)."""
        if self._next_normal + count > self._normals.size:
            rest = self._normals[self._next_normal :]
            fresh = self._rng.standard_normal(max(_NOISE_BLOCK, count - rest.size))
            self._normals = np.concatenate([rest, fresh])
            self._next_normal = 0
        out = self._normals[self._next_normal : self._next_normal + count]
        self._next_normal += count
        return out

    @property
    def mount_m(self) -> tuple[float, float, float]:
        """Mount point (x, y, z) from the mass centre, FLU, m."""
        c = self.config
        return (c.mount_x_m, c.mount_y_m, c.mount_z_m)

    def measure(
        self,
        acceleration_mps2: NDArray[np.float64],
        roll_rad: NDArray[np.float64] | float,
        pitch_rad: NDArray[np.float64] | float,
        roll_rate_rps: NDArray[np.float64] | float,
        pitch_rate_rps: NDArray[np.float64] | float,
        *,
        one_by_one: bool = False,
    ) -> ImuSamples:
        """IMU readings from the kinematics of the mount point.

        Args:
            acceleration_mps2: kinematic acceleration of the mount (K, 3), FLU.
            roll_rad, pitch_rad: body attitude (K,) rad (or one value for all K).
            roll_rate_rps, pitch_rate_rps: body rates (K,) rad/s (or one value).
            one_by_one: the readings of K calls of one sample each (the noise drawn
                sample by sample), not of ``rng.normal(0, sigma, (K, 3))`` for the
                force, then for the rate.
        """
        acc = np.ascontiguousarray(acceleration_mps2, dtype=np.float64)
        if acc.ndim != 2 or acc.shape[1] != 3:
            raise VehicleError(f"IMU acceleration must be (K, 3), got {acc.shape}")
        k = acc.shape[0]
        attitude = np.empty((k, 4))
        for column, values in enumerate((roll_rad, pitch_rad, roll_rate_rps, pitch_rate_rps)):
            attitude[:, column] = values
        # As rng.normal(0, sigma, (k, 3)) for the force, then for the rate (or, one by one,
        # (1, 3) and (1, 3) per sample): 0 + sigma z.
        return ImuSamples(
            *imu_kernels.imu_readings(
                G_MPS2,
                acc,
                attitude,
                self.accel_bias_mps2,
                self.gyro_bias_rps,
                float(self.accel_sigma_mps2),
                float(self.gyro_sigma_rps),
                self._standard_normals(6 * k),
                one_by_one,
            )
        )
