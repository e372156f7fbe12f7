"""Quasi-steady wind forces on a moving road vehicle (seed eq. 7, after Baker 1991).

A vehicle drives along the deck at the signed speed ``v`` (m/s along map +x; negative:
toward -x). Its body frame is FLU (REP 103): forward along its heading ``h = sign(v)``
(``+x`` for ``v = 0``), left ``h y``, up ``z``. With the wind velocity ``W`` at its position
(mean + gust, map axes), the air moves relative to the vehicle at ``r = W - (v, 0, 0)``,
in body axes ``r_f = h r_x``, ``r_l = h r_y``. Then (eq. 7a-g)::

    U_r = sqrt(r_f^2 + r_l^2)                      relative wind speed (horizontal)
    phi = atan2(|r_l|, -r_f)                        yaw angle of the relative wind, [0, pi]

For a cross wind ``W = (0, s (V0 + u), w)`` this is the seed's
``U_r^2 = v^2 + (V0 + u)^2`` and ``tan phi = (V0 + u) / v``. The vertical gust is not part of
Baker's horizontal relative wind and is neglected here.

Coefficients come from :class:`~sim_core.wind.config.VehicleAeroConfig` tables at
``phi' = min(phi, pi - phi)``; with ``sigma = sign(r_l)`` (+1 if the air moves toward the
vehicle's left, the leeward side) and ``mirror = -1`` for a wind from behind
(``phi > pi/2``), else +1, the loads at the mass centre in FLU are::

    Fx = 0                                        (constant speed: drag is the driveline's)
    Fy = sigma q A_S C_S                           side force, toward leeward
    Fz = q A_T C_L                                 lift, up
    Mx = -sigma q A_S h_R C_R                      leeward roll (top toward leeward)
    My = -mirror q A_T h_P C_P                     C_P > 0 nose up, i.e. negative about +y
    Mz = sigma mirror q A_S d_e C_Y                C_Y > 0 turns the nose to leeward

with ``q = rho U_r^2 / 2``. Sources and approximations are in the config's docstring.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sim_core.wind.config import VehicleAeroConfig
from sim_core.wind.errors import WindInputError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class VehicleAeroLoads:
    """Aerodynamic loads on vehicles; every array has the vehicles' shape ``(...)``.

    Attributes:
        relative_speed_mps: U_r, m/s.
        yaw_angle_rad: phi in [0, pi], rad.
        side_force_n, lift_n: F_S, F_L, N (signed as in FLU: side positive to the left).
        roll_moment_nm, pitch_moment_nm, yaw_moment_nm: moments about the FLU axes, N m.
    """

    relative_speed_mps: FloatArray
    yaw_angle_rad: FloatArray
    side_force_n: FloatArray
    lift_n: FloatArray
    roll_moment_nm: FloatArray
    pitch_moment_nm: FloatArray
    yaw_moment_nm: FloatArray

    @property
    def wrench_body(self) -> FloatArray:
        """(Fx, Fy, Fz, Mx, My, Mz) in the body frame FLU, shape (..., 6), N and N m."""
        zero = np.zeros_like(self.side_force_n)
        return np.stack(
            [
                zero,
                self.side_force_n,
                self.lift_n,
                self.roll_moment_nm,
                self.pitch_moment_nm,
                self.yaw_moment_nm,
            ],
            axis=-1,
        )


def vehicle_aero_loads(
    speed_mps: ArrayLike,
    wind_map_mps: ArrayLike,
    aero: VehicleAeroConfig,
    *,
    air_density_kgpm3: float = 1.2,
    heading: int | None = None,
) -> VehicleAeroLoads:
    """Side force, lift and rolling, pitching, yawing moments of eq. 7 (module docstring).

    Args:
        speed_mps: signed speed along map x, shape (...).
        wind_map_mps: wind velocity (mean + gust) at each vehicle in map axes, shape (..., 3)
            (e.g. :meth:`~sim_core.wind.field.SampledWindField.velocity_map`).
        aero: coefficient tables and reference areas and lengths.
        air_density_kgpm3: rho (the seed's 1.2 kg/m^3).
        heading: +1 or -1, the way the vehicles face along map x; default the sign of
            ``speed_mps`` (+1 at 0), which a vehicle standing still cannot tell.

    Returns:
        The loads at the mass centre in the body frame FLU.
    """
    speed = np.asarray(speed_mps, dtype=float)
    wind = np.asarray(wind_map_mps, dtype=float)
    if wind.shape != (*speed.shape, 3):
        raise WindInputError(
            f"wind_map_mps has shape {wind.shape}, expected speed's shape + (3,) = "
            f"{(*speed.shape, 3)}"
        )
    if not (np.all(np.isfinite(speed)) and np.all(np.isfinite(wind))):
        raise WindInputError("vehicle speeds and winds must be finite")
    if heading is not None and heading not in (1, -1):
        raise WindInputError(f"heading = {heading!r} must be 1 or -1")
    facing = np.where(speed < 0.0, -1.0, 1.0) if heading is None else float(heading)
    forward = facing * (wind[..., 0] - speed)
    left = facing * wind[..., 1]
    relative = np.hypot(forward, left)
    yaw = np.arctan2(np.abs(left), -forward)
    behind = yaw > 0.5 * np.pi
    table_deg = np.degrees(np.where(behind, np.pi - yaw, yaw))
    mirror = np.where(behind, -1.0, 1.0)
    leeward = np.where(left < 0.0, -1.0, 1.0)
    grid = np.asarray(aero.yaw_deg)

    def coefficient(values: tuple[float, ...]) -> FloatArray:
        return np.interp(table_deg, grid, values)

    q = 0.5 * air_density_kgpm3 * relative**2
    return VehicleAeroLoads(
        relative_speed_mps=relative,
        yaw_angle_rad=yaw,
        side_force_n=leeward * q * aero.side_area_m2 * coefficient(aero.side),
        lift_n=q * aero.top_area_m2 * coefficient(aero.lift),
        roll_moment_nm=-leeward
        * q
        * aero.side_area_m2
        * aero.roll_lever_m
        * coefficient(aero.roll),
        pitch_moment_nm=-mirror
        * q
        * aero.top_area_m2
        * aero.pitch_lever_m
        * coefficient(aero.pitch),
        yaw_moment_nm=leeward
        * mirror
        * q
        * aero.side_area_m2
        * aero.yaw_lever_m
        * coefficient(aero.yaw),
    )
