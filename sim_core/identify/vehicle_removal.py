"""Remove the test car's own dynamics from its lateral IMU channel: the contact-point response.

Yang et al. (2018, "Contact-point response for modal identification of bridges by a moving
test vehicle", Int. J. Struct. Stab. Dyn. 18(5), 1850073) back-calculate, from the body
response of a single-DOF test vehicle, the motion of the road under its wheel: the vehicle
frequency cancels out and only the bridge's remains. Here the same idea is derived for the
**sway equation** of the two-axle car of :mod:`sim_core.vehicle.model` (and any model built
like it), with the model's own matrices.

Sway row of ``M q'' + C q' + K q = Q_wind + A^T (k r + c r')``, with ``K = A^T diag(k) A``:
only the lateral elements ``e`` (at the roll-centre height) have a sway entry, so

    m y'' = sum_e [k_e (r_e - a_e.q) + c_e (r_e' - a_e.q')] + F_y,

with ``a_e.q = y - z_r phi`` for the KPH car (``z_r`` the roll-centre height relative to the
mass centre, -0.25 m). Both axles' contacts are taken to move alike, ``r_e = r``: they are
2.6 m apart while the deck's lateral mode shapes vary over hundreds of metres. In the
frequency domain (``D(w) = sum_e (k_e + i w c_e)``, accelerations ``X'' = -w^2 X``):

    R''(w) = [sum_e (k_e + i w c_e) a_e.Q''(w) - w^2 (m Y''(w) - F_y(w))] / D(w).

Body motion from the IMU (conventions of :mod:`sim_core.sensors.imu`: specific force
``f_y = a_y + g phi`` at the mount, gyro ``(phi', theta', 0)``):

* roll ``Phi = G_x / (i w)`` and pitch ``Theta = G_y / (i w)``: frequency-domain integration
  of the gyro, cut below ``low_cut_hz`` (the gyro's turn-on bias and the integration's
  ``1/w`` make the lowest frequencies meaningless); ``Phi'' = i w G_x``;
* sway acceleration at the mass centre: ``Y'' = F_y - g Phi - (lever arm)``, the lever arm
  term being the roll/pitch part of the mount's lateral acceleration (from
  :meth:`~sim_core.vehicle.model.VehicleModel.point_motion`: ``y_mount'' = y'' - z_m
  phi''`` for a mount ``z_m`` above the mass centre).

The wind's side force on the car ``F_y`` is **not measured**: it is set to zero, so the
recovered contact acceleration carries the residual ``F_y''(w) / D(w) = -w^2 F_y / D``
(about ``F_y'' / (2 k_lat)`` well below the car's sway frequencies). On the simulated KPH
crossing in a 20 m/s cross wind this residual, not the IMU noise, is what limits the
recovery above 1 Hz.

Band: the result is band-limited by a weight ``W(f)``: 0 below ``low_cut_hz / 2``, a raised
cosine up to 1 at ``low_cut_hz``, 1 up to ``high_cut_hz``, a raised cosine down to 0 at
``1.5 high_cut_hz``. Above the car's frequencies the factor ``w^2 m / D`` grows like
``w m / c`` and would amplify the accelerometer noise without bound. Each record is
detrended and zero padded (``pad_factor``) before the FFT to keep the circular wrap away;
transients of about ``1 / low_cut_hz`` remain at its two ends, so pass the whole crossing
(approach included) and cut the on-bridge part afterwards.

Other approximations: small angles; no tyre side slip (the model's own assumption); the
gravity P-delta roll stiffness neglected (as in the model).

**On tyres** (``lateral = "tyre"``, :mod:`sim_core.vehicle.model`) the car yaws and steers,
and the sway equation holds the steering angle, which the IMU does not measure. The rear
tyres are not steered, so the rear axle's side force gives the deck's lateral velocity
under it without the steering, from what a real team has (the accelerometer, the gyro's
roll and yaw rates, the odometry's speed U and the car's nominal parameters):

    F_r = [a (m A - F_y) - (I_z i w R - M_z)] / (a + b)      (sway and yaw rows, F_f out)
    V = (A - U R) / (i w)                                     (side slip: v' = a_y - U r)
    R_d' = V + h_r i w Phi - b R + U F_r / C_r                (rear slip angle, F_r = C_r alpha_r)

with A the body's lateral acceleration at the mass centre (the specific force less ``g Phi``
and the mount's lever arms ``-z_m phi'' + x_m psi''``), R the yaw rate, a and b the mass
centre's distances to the axles, h_r the roll centre's depth below the mass centre, C_r the rear
axle's cornering stiffness, and the unmeasured wind loads F_y, M_z set to zero (their
residual ``U F_y a / ((a + b) C_r)`` and the moment's, which
:mod:`~sim_core.identify.wind_compensation` fits and takes out). The driver's lane keeping, whose
side forces lie at 0.1-0.3 Hz with accelerations near 0.15 m/s^2, cancels out of R_d'
exactly for the exact parameters; a parameter error leaves its share (e.g. a 10 % error of
C_r leaves 10 % of ``U F_r / C_r``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sim_core.config import ConfigBase, param
from sim_core.errors import ConfigError
from sim_core.identify.errors import IdentifyError, SpectrumInputError
from sim_core.vehicle.config import G_MPS2
from sim_core.vehicle.model import DIRECTION_Y, VehicleModel

#: Body DOFs whose accelerations the IMU gives: sway from the accelerometer, roll and pitch
#: from the gyro (x and y axes).
_GYRO_AXIS = {"phi": 0, "theta": 1}


@dataclass(frozen=True, kw_only=True)
class ContactRecoveryConfig(ConfigBase):
    """Band and corrections of the contact-point recovery (see the module docstring)."""

    low_cut_hz: float = param(
        0.2, unit="Hz", doc="below: gyro integration and output cut (taper from half)", gt=0.0
    )
    high_cut_hz: float = param(
        3.0, unit="Hz", doc="above: output cut (taper to 1.5 x this)", gt=0.0
    )
    pad_factor: int = param(2, doc="FFT length >= pad_factor x record", ge=1, le=16)
    gravity_correction: bool = param(True, doc="subtract g phi from the lateral specific force")
    lever_arm_correction: bool = param(True, doc="refer the IMU's acceleration to the mass centre")

    def check(self) -> None:
        if self.high_cut_hz <= self.low_cut_hz:
            raise ConfigError(
                f"high_cut_hz = {self.high_cut_hz} must exceed low_cut_hz = {self.low_cut_hz}"
            )


@dataclass(frozen=True)
class ContactResponse:
    """The recovered lateral contact-point motion and the body motion it came from (K,).

    Attributes:
        acceleration_mps2: lateral contact acceleration r'' (map y), m/s^2.
        displacement_m: its double integral r (band-limited, zero mean), m.
        sway_acceleration_mps2: body sway acceleration at the mass centre y'', m/s^2.
        roll_rad: integrated roll phi (band-limited), rad.
        sample_rate_hz: Hz.
    """

    acceleration_mps2: NDArray[np.float64]
    displacement_m: NDArray[np.float64]
    sway_acceleration_mps2: NDArray[np.float64]
    roll_rad: NDArray[np.float64]
    sample_rate_hz: float


@dataclass(frozen=True)
class TyreTerms:
    """What the recovery on tyres needs (module docstring), SI units: the body's mass and
    yaw inertia, the mass centre's distances to the front and rear axle, the rear axle's
    cornering stiffness (both tyres), the roll centre's height below the mass centre and
    the IMU mount (x forward, z up of the mass centre)."""

    mass_kg: float
    yaw_inertia_kgm2: float
    front_m: float
    rear_m: float
    rear_cornering_nprad: float
    roll_centre_below_m: float
    mount_x_m: float
    mount_z_m: float

    @classmethod
    def from_vehicle(cls, model: VehicleModel, mount_m: tuple[float, float, float]) -> TyreTerms:
        """The terms of a model on tyres (:meth:`VehicleModel.on_tyres_model`)."""
        names = model.dof_names
        lateral = np.flatnonzero(model.direction == DIRECTION_Y)
        rear = int(lateral[np.argmin(model.x_offset_m[lateral])])
        front = int(lateral[np.argmax(model.x_offset_m[lateral])])
        psi = names.index("psi")
        rear_c = float(model.element_damping[rear] * model.speed_mps)
        return cls(
            mass_kg=float(model.mass[0, 0]),
            yaw_inertia_kgm2=float(model.mass[psi, psi]),
            front_m=float(model.x_offset_m[front]),
            rear_m=float(-model.x_offset_m[rear]),
            rear_cornering_nprad=rear_c,
            roll_centre_below_m=float(model.body_vectors[rear, names.index("phi")]),
            mount_x_m=float(mount_m[0]),
            mount_z_m=float(mount_m[2]),
        )


@dataclass(frozen=True)
class LateralContactModel:
    """What the recovery needs of a vehicle model, taken from its matrices.

    Attributes:
        mass_row_kg: the sway row of the mass matrix on (y, phi, theta).
        element_stiffness_npm, element_damping_nspm: the lateral elements' k_e, c_e.
        element_vectors: their body vectors a_e on (y, phi, theta), (n_lat, 3).
        mount_vector: the IMU mount's lateral acceleration on (y'', phi'', theta'') (3,).
        tyre: on tyres, the terms of the rear axle's recovery (then the sway row's fields
            describe the roll and pitch lever arms only); None on the rail.
    """

    mass_row_kg: NDArray[np.float64]
    element_stiffness_npm: NDArray[np.float64]
    element_damping_nspm: NDArray[np.float64]
    element_vectors: NDArray[np.float64]
    mount_vector: NDArray[np.float64]
    tyre: TyreTerms | None = None

    @classmethod
    def from_vehicle(
        cls, model: VehicleModel, mount_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ) -> LateralContactModel:
        """Extract the sway equation of ``model`` for an IMU at ``mount_m`` (x, y, z from the
        mass centre, FLU, m).

        Raises:
            IdentifyError: the model has no sway DOF or lateral element, or its sway row
                involves a DOF the IMU does not give (bounce), or a vertical element acts
                on sway.
        """
        names = model.dof_names
        if model.on_tyres:
            rail = cls(
                mass_row_kg=np.array([model.mass[0, 0], 0.0, 0.0]),
                element_stiffness_npm=np.zeros(0),
                element_damping_nspm=np.zeros(0),
                element_vectors=np.zeros((0, 3)),
                mount_vector=np.array([1.0, -mount_m[2], 0.0]),
                tyre=TyreTerms.from_vehicle(model, mount_m),
            )
            return rail
        if "y" not in names or "phi" not in names:
            raise IdentifyError(
                f"vehicle model with DOFs {names} has no sway and roll: no lateral contact"
            )
        lateral = model.direction == DIRECTION_Y
        if not np.any(lateral):
            raise IdentifyError("vehicle model has no lateral suspension element")
        sway = names.index("y")
        measured = [sway] + [names.index(n) for n in _GYRO_AXIS if n in names]
        others = [j for j in range(len(names)) if j not in measured]
        if np.any(model.body_vectors[~lateral, sway] != 0.0):
            raise IdentifyError("a vertical suspension element acts on sway: not supported")
        vectors = model.body_vectors[lateral]
        if others and (
            np.any(vectors[:, others] != 0.0) or np.any(model.mass[sway, others] != 0.0)
        ):
            raise IdentifyError("the sway equation involves a DOF the IMU does not measure")
        point = model.point_motion(np.eye(len(names)), mount_m)[:, 1]  # y'' of the mount
        if others and np.any(point[others] != 0.0):
            raise IdentifyError("the mount's lateral acceleration involves an unmeasured DOF")
        if point[sway] != 1.0:
            raise IdentifyError("the mount's lateral acceleration must follow sway one to one")
        full = np.zeros(3)  # on (y, phi, theta); theta stays 0 for a model without pitch
        cols = [0] + [1 + i for i, n in enumerate(_GYRO_AXIS) if n in names]

        def pick(row: NDArray[np.float64]) -> NDArray[np.float64]:
            out = full.copy()
            out[cols] = row[measured]
            return out

        return cls(
            mass_row_kg=pick(model.mass[sway]),
            element_stiffness_npm=np.asarray(model.element_stiffness[lateral], dtype=np.float64),
            element_damping_nspm=np.asarray(model.element_damping[lateral], dtype=np.float64),
            element_vectors=np.vstack([pick(v) for v in vectors]),
            mount_vector=pick(point),
        )

    @classmethod
    def from_scenario(cls, scenario: Any) -> LateralContactModel:
        """:meth:`from_vehicle` for a scenario's test car and IMU mount."""
        imu = scenario.imu
        return cls.from_vehicle(
            VehicleModel.from_config(scenario.test_car, scenario.driver),
            (imu.mount_x_m, imu.mount_y_m, imu.mount_z_m),
        )

    def impedance(self, frequency_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
        """``D(w) = sum_e (k_e + i w c_e)``, N/m."""
        w = 2.0 * np.pi * np.asarray(frequency_hz, dtype=np.float64)
        return np.asarray(
            np.sum(self.element_stiffness_npm) + 1j * w * np.sum(self.element_damping_nspm),
            dtype=np.complex128,
        )


def band_weight(
    frequency_hz: NDArray[np.float64], low_cut_hz: float, high_cut_hz: float
) -> NDArray[np.float64]:
    """``W(f)``: 0 below ``low/2``, raised cosine to 1 at ``low``, 1 to ``high``, raised
    cosine to 0 at ``1.5 high``."""
    f = np.asarray(frequency_hz, dtype=np.float64)
    w = np.ones_like(f)
    lo0, lo1 = 0.5 * low_cut_hz, low_cut_hz
    hi0, hi1 = high_cut_hz, 1.5 * high_cut_hz
    rising = (f > lo0) & (f < lo1)
    w[f <= lo0] = 0.0
    w[rising] = 0.5 - 0.5 * np.cos(np.pi * (f[rising] - lo0) / (lo1 - lo0))
    falling = (f > hi0) & (f < hi1)
    w[falling] = 0.5 + 0.5 * np.cos(np.pi * (f[falling] - hi0) / (hi1 - hi0))
    w[f >= hi1] = 0.0
    return w


def detrended(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``x`` less its least-squares line (the record's mean and linear trend)."""
    ramp = np.arange(x.size, dtype=np.float64)
    slope, intercept = np.polyfit(ramp, x, 1)
    return np.asarray(x - (slope * ramp + intercept), dtype=np.float64)


def recover_lateral_contact(
    specific_force_y_mps2: ArrayLike,
    angular_velocity_rps: ArrayLike,
    sample_rate_hz: float,
    model: VehicleModel | LateralContactModel,
    *,
    mount_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    config: ContactRecoveryConfig | None = None,
    speed_mps: float | None = None,
) -> ContactResponse:
    """Recover the lateral contact-point motion r from the IMU (see the module docstring).

    Args:
        specific_force_y_mps2: lateral (body y) specific force (K,), m/s^2, gravity included.
        angular_velocity_rps: gyro (K, 3) FLU (x = roll rate, y = pitch rate), or the roll
            rate alone (K,), rad/s.
        sample_rate_hz: Hz.
        model: the test car's :class:`VehicleModel` (then ``mount_m`` places the IMU) or an
            already extracted :class:`LateralContactModel`.
        mount_m: IMU mount (x, y, z) from the mass centre, FLU, m.
        config: band and corrections; default :class:`ContactRecoveryConfig()`.
        speed_mps: the odometry's speed, m/s (needed on tyres, with the gyro's z).

    Raises:
        IdentifyError: a car on tyres without the speed or the yaw rate.
    """
    cfg = ContactRecoveryConfig() if config is None else config
    lat = (
        model
        if isinstance(model, LateralContactModel)
        else LateralContactModel.from_vehicle(model, mount_m)
    )
    fy = np.asarray(specific_force_y_mps2, dtype=np.float64)
    gyro = np.asarray(angular_velocity_rps, dtype=np.float64)
    if gyro.ndim == 1:
        gyro = np.column_stack([gyro, np.zeros_like(gyro)])
    if fy.ndim != 1 or fy.size < 16 or gyro.ndim != 2 or gyro.shape[0] != fy.size:
        raise SpectrumInputError(
            f"specific force {fy.shape} and angular velocity {gyro.shape} must be (K,) and "
            "(K, 3) or (K,) with K >= 16"
        )
    if not (np.all(np.isfinite(fy)) and np.all(np.isfinite(gyro))):
        raise SpectrumInputError("IMU samples hold non-finite values")
    if not sample_rate_hz > 0.0:
        raise SpectrumInputError(f"sample_rate_hz = {sample_rate_hz!r} must be > 0")
    if lat.tyre is not None:
        if speed_mps is None or not speed_mps > 0.0 or gyro.shape[1] < 3:
            raise IdentifyError(
                "a car on tyres needs the odometry's speed and the gyro's yaw rate (K, 3) "
                "to remove its own path from the lateral channel"
            )
        return _recover_on_tyres(fy, gyro, float(sample_rate_hz), lat.tyre, cfg, speed_mps)
    n = fy.size
    nfft = 1 << int(np.ceil(np.log2(cfg.pad_factor * n)))
    f = np.asarray(np.fft.rfftfreq(nfft, d=1.0 / sample_rate_hz), dtype=np.float64)
    iw = 2j * np.pi * f
    weight = band_weight(f, cfg.low_cut_hz, cfg.high_cut_hz)
    keep = weight > 0.0
    Fy = np.fft.rfft(detrended(fy), nfft)
    rates = [np.fft.rfft(detrended(gyro[:, axis]), nfft) for axis in (0, 1)]
    # angular accelerations (i w G) and angles (G / i w), on (phi, theta)
    angular_acc = [iw * g for g in rates]
    angles = [np.zeros_like(g) for g in rates]
    for a, g in zip(angles, rates, strict=True):
        a[keep] = g[keep] / iw[keep]
    mount_y = Fy - (G_MPS2 * angles[0] if cfg.gravity_correction else 0.0)
    if cfg.lever_arm_correction:
        sway_acc = mount_y - sum(lat.mount_vector[1 + j] * angular_acc[j] for j in range(2))
    else:
        sway_acc = mount_y
    body_acc = [sway_acc, *angular_acc]  # Q'' on (y, phi, theta)
    stiffness_sum = np.zeros(f.size, dtype=np.complex128)
    for k_e, c_e, a_e in zip(
        lat.element_stiffness_npm, lat.element_damping_nspm, lat.element_vectors, strict=True
    ):
        stiffness_sum += (k_e + iw * c_e) * sum(a_e[j] * body_acc[j] for j in range(3))
    inertia = sum(lat.mass_row_kg[j] * body_acc[j] for j in range(3))
    R_acc = (stiffness_sum + (iw**2) * inertia) / lat.impedance(f)
    R_acc = np.where(keep, R_acc * weight, 0.0)
    R_disp = np.zeros_like(R_acc)
    R_disp[keep] = R_acc[keep] / iw[keep] ** 2

    return _response(
        (
            R_acc,
            R_disp,
            np.where(keep, sway_acc * weight, 0.0),
            np.where(keep, angles[0] * weight, 0.0),
        ),
        nfft,
        n,
        sample_rate_hz,
    )


def _recover_on_tyres(
    fy: NDArray[np.float64],
    gyro: NDArray[np.float64],
    sample_rate_hz: float,
    tyre: TyreTerms,
    cfg: ContactRecoveryConfig,
    speed_mps: float,
) -> ContactResponse:
    """The rear axle's deck acceleration on tyres (module docstring), band-limited."""
    n = fy.size
    nfft = 1 << int(np.ceil(np.log2(cfg.pad_factor * n)))
    f = np.asarray(np.fft.rfftfreq(nfft, d=1.0 / sample_rate_hz), dtype=np.float64)
    iw = 2j * np.pi * f
    weight = band_weight(f, cfg.low_cut_hz, cfg.high_cut_hz)
    keep = weight > 0.0
    spectra = np.fft.rfft(detrended(fy), nfft)
    roll_rate, yaw_rate = (np.fft.rfft(detrended(gyro[:, axis]), nfft) for axis in (0, 2))
    roll = np.zeros_like(roll_rate)
    roll[keep] = roll_rate[keep] / iw[keep]
    lateral = spectra - (G_MPS2 * roll if cfg.gravity_correction else 0.0)
    if cfg.lever_arm_correction:  # the mount's -z_m phi'' + x_m psi''
        lateral = lateral + tyre.mount_z_m * iw * roll_rate - tyre.mount_x_m * iw * yaw_rate
    side_slip = np.zeros_like(lateral)
    side_slip[keep] = (lateral[keep] - speed_mps * yaw_rate[keep]) / iw[keep]
    rear_force = (
        tyre.front_m * tyre.mass_kg * lateral - tyre.yaw_inertia_kgm2 * iw * yaw_rate
    ) / (tyre.front_m + tyre.rear_m)
    deck_velocity = (
        side_slip
        + tyre.roll_centre_below_m * roll_rate
        - tyre.rear_m * yaw_rate
        + speed_mps * rear_force / tyre.rear_cornering_nprad
    )
    acc = np.where(keep, iw * deck_velocity * weight, 0.0)
    disp = np.zeros_like(acc)
    disp[keep] = acc[keep] / iw[keep] ** 2

    return _response(
        (acc, disp, np.where(keep, lateral * weight, 0.0), np.where(keep, roll * weight, 0.0)),
        nfft,
        n,
        sample_rate_hz,
    )


def _response(
    spectra: tuple[NDArray[np.complex128], ...], nfft: int, n: int, sample_rate_hz: float
) -> ContactResponse:
    """A :class:`ContactResponse` from the rfft spectra (length ``nfft``) of its
    acceleration, displacement, sway acceleration and roll, each back to its first n
    samples."""
    acc, disp, sway, roll = (
        np.asarray(np.fft.irfft(x, nfft)[:n], dtype=np.float64) for x in spectra
    )
    return ContactResponse(
        acceleration_mps2=acc,
        displacement_m=disp,
        sway_acceleration_mps2=sway,
        roll_rad=roll,
        sample_rate_hz=float(sample_rate_hz),
    )


def recover_from_crossing(
    result: Any, scenario: Any, config: ContactRecoveryConfig | None = None
) -> ContactResponse:
    """:func:`recover_lateral_contact` on a whole
    :class:`~sim_core.vbi.simulate.CrossingResult` of ``scenario`` (its test car and IMU
    mount); cut the on-bridge part with ``result.on_bridge``."""
    t = np.asarray(result.t_s, dtype=np.float64)
    rate = 1.0 / float(np.median(np.diff(t)))
    return recover_lateral_contact(
        np.asarray(result.imu_specific_force_mps2)[:, 1],
        np.asarray(result.imu_angular_velocity_rps),
        rate,
        LateralContactModel.from_scenario(scenario),
        config=config,
        speed_mps=float(np.median(result.car_speed_mps)),
    )
