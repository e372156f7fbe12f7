"""Ultrasonic anemometer on the test car's roof mast: the air velocity relative to the head.

A sonic anemometer measures the velocity of the air relative to its own sensing head, in its
own axes. On the car (:class:`~sim_core.vehicle.config.AnemometerConfig`, a Gill WindMaster
grade), with the wind velocity ``W`` in ``map`` at the car's station (mean + gust, the field
of :mod:`sim_core.wind.field`), the car's heading ``h`` (+1 toward map +x), its mass-centre
velocity ``v_c`` in level body axes (forward speed, sway rate, bounce rate), its body rates
``omega = (phi', theta', 0)`` and the head at ``r_m`` from the mass centre (FLU):

    r_level = (h W_x, h W_y, W_z) - v_c - omega x r_m        level body axes
    r_body  = r_level - alpha x r_level,   alpha = (phi, theta, 0)   small-angle tilt
    reading = Rz(delta) r_body + n                         delta: mast yaw misalignment

so a car at rest in calm air reads zero, a car driving at ``v`` in calm air reads
``(-v, 0, 0)``, and a cross wind from the right at ``V0`` reads ``(-v, V0, 0)`` (air moving
toward the car's left). The body's sway and roll are in the reading (a mast 1.9 m above the
mass centre moves ``-z_m phi'`` sideways), as on a real car.

Noise: white, per axis ``sigma = a |r_body| / sqrt(3)`` so that the rms error of the vector is
``a`` times its speed (``accuracy_rms_fraction``); a constant yaw misalignment ``delta`` of the
mast drawn once (``misalignment_sigma_deg``); the output rounded to ``resolution_mps``.

Approximations: the field is the deck-level field of the wind model at the car's station (no
height profile between the deck's reference height and the mast head, no flow distortion by
the car body, whose upwash a real installation calibrates out); the transducer path averaging
(about 0.15 m) is neglected against the field's spacing.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from sim_core.vehicle.config import AnemometerConfig


class AnemometerModel:
    """Noise, resolution and mast misalignment of one anemometer, drawn from a seeded generator.

    Args:
        config: rate, mount and accuracy.
        rng: seeded generator; the misalignment is drawn at construction, the white noise at
            each :meth:`measure` call, in call order.
    """

    def __init__(self, config: AnemometerConfig, rng: np.random.Generator) -> None:
        self.config = config
        self._rng = rng
        self.misalignment_rad = math.radians(float(rng.normal(0.0, config.misalignment_sigma_deg)))
        c, s = math.cos(self.misalignment_rad), math.sin(self.misalignment_rad)
        self._yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    @property
    def mount_m(self) -> tuple[float, float, float]:
        """Sensing head (x, y, z) from the mass centre, FLU, m."""
        return self.config.mount_m

    def relative_air_velocity(
        self,
        wind_map_mps: NDArray[np.float64],
        heading: NDArray[np.int64] | int,
        velocity_level_mps: NDArray[np.float64],
        roll_rad: NDArray[np.float64] | float,
        pitch_rad: NDArray[np.float64] | float,
        roll_rate_rps: NDArray[np.float64] | float,
        pitch_rate_rps: NDArray[np.float64] | float,
    ) -> NDArray[np.float64]:
        """Noise-free air velocity relative to the head in body FLU, m/s (module
        docstring; ``velocity_level_mps``: the mass centre's (forward, sway, bounce) rates):
        (3,) for one instant, or (K, 3) for winds and rates (K, 3) and the rest (K,)."""
        h = np.where(np.asarray(heading) >= 0, 1.0, -1.0)
        w = np.asarray(wind_map_mps, dtype=np.float64)
        base = np.asarray(velocity_level_mps, dtype=np.float64)
        rx, ry, rz = self.mount_m
        roll, pitch = np.asarray(roll_rad), np.asarray(pitch_rad)
        roll_rate, pitch_rate = np.asarray(roll_rate_rps), np.asarray(pitch_rate_rps)
        # omega x r with omega = (roll rate, pitch rate, 0), then alpha x level with alpha =
        # (roll, pitch, 0): the cross products written out
        head_x = base[..., 0] + pitch_rate * rz
        head_y = base[..., 1] - roll_rate * rz
        head_z = base[..., 2] + (roll_rate * ry - pitch_rate * rx)
        lx = h * w[..., 0] - head_x
        ly = h * w[..., 1] - head_y
        lz = w[..., 2] - head_z
        return np.stack([lx - pitch * lz, ly + roll * lz, lz - (roll * ly - pitch * lx)], axis=-1)

    def measure(self, relative_body_mps: NDArray[np.float64]) -> NDArray[np.float64]:
        """The reading, m/s, of the true relative air velocity ``relative_body_mps``: (3,)
        for one instant, or (K, 3) for K instants in order (the noise drawn instant by
        instant, the numbers of K calls)."""
        r = np.asarray(relative_body_mps, dtype=np.float64)
        rows = r.reshape(-1, 3)
        cfg = self.config
        speed = np.sqrt(
            rows[:, 0] * rows[:, 0] + rows[:, 1] * rows[:, 1] + rows[:, 2] * rows[:, 2]
        )
        sigma = cfg.accuracy_rms_fraction * speed / math.sqrt(3.0)
        yaw = self._yaw
        turned = np.stack(
            [
                yaw[0, 0] * rows[:, 0] + yaw[0, 1] * rows[:, 1],
                yaw[1, 0] * rows[:, 0] + yaw[1, 1] * rows[:, 1],
                rows[:, 2],
            ],
            axis=1,
        )
        reading = turned + sigma[:, None] * self._rng.standard_normal(rows.shape)
        if cfg.resolution_mps > 0.0:
            reading = np.round(reading / cfg.resolution_mps) * cfg.resolution_mps
        return np.asarray(reading.reshape(r.shape), dtype=np.float64)
