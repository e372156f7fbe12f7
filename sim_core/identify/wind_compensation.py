"""Take the car's response to the wind on its own body out of the recovered contact motion.

The lateral contact-point recovery (:mod:`~sim_core.identify.vehicle_removal`) solves the sway
row ``m y'' = sum_e [k_e (r - a_e.q) + c_e (r' - a_e.q')] + F_y`` for the road's motion
``r`` with the wind's side force ``F_y`` unknown and set to zero, so its output carries

    R''_est(w) = R''(w) - w^2 F_y(w) / D(w),      D(w) = sum_e (k_e + i w c_e).

A real test car measures the air it drives through: the roof anemometer
(:mod:`sim_core.sensors.anemometer`) gives the relative air velocity ``(r_f, r_l, r_z)`` in
body axes. Baker's (1991) quasi-steady side force (the seed's eq. 7) is

    F_y = s (rho / 2) A_S C_S(phi) U_r^2,   U_r^2 = r_f^2 + r_l^2,   tan phi = |r_l| / -r_f,

``s = sign(r_l)``. Around the crossing's mean yaw angle ``phi_0`` (45 deg for 72 km/h in a
20 m/s cross wind, gusts moving it by a few degrees) ``C_S(phi) ~ c_0 + c_1 (phi - phi_0)``,
so ``F_y`` is a linear combination of two regressors measured by the anemometer::

    g_0 = s U_r^2,     g_1 = s U_r^2 (phi - phi_0).

Their responses ``h_k = IFFT(T(w) G_k(w) W(f))``, with the rail's transfer ``T = w^2 / D``
(the recovery's own band weight ``W``, detrending and padding; ``D`` from the estimator's
nominal car model), enter the recovered
signal as ``R''_est = R'' - sum_k theta_k h_k`` with unknown ``theta_k = (rho/2) A_S c_k``.
They are found per pass by least squares (the deck's narrow-band motion is nearly orthogonal
to the broadband gust regressors), and the compensated signal is
``R''_est + sum_k theta_k h_k``. No aerodynamic coefficient, area or air density of the car is
assumed: an error in them cannot bias the result. What is assumed: the nominal car's ``D``
(its lateral stiffness and damping), the anemometer's mast height (to take the head's
``-z_m phi'`` sway out of ``r_l`` with the gyro's roll rate), and a linear ``C_S`` over the
crossing's yaw-angle range.

**On tyres** (:class:`~sim_core.identify.vehicle_removal.TyreTerms`) the recovery works on
the rear axle: its side force ``F_r = [a (m A - F_y) - (I_z r' - M_z)] / (a + b)`` (sway and
yaw rows) is computed with the unmeasured side force ``F_y`` and yaw moment ``M_z`` set to
zero, and enters the deck's velocity as ``U F_r / C_r``. So the recovered acceleration
carries

    R''_est(w) = R''(w) + i w U (a F_y(w) - M_z(w)) / ((a + b) C_r)

(U the odometry's speed, C_r the rear axle's cornering stiffness, a and b the mass centre's
distances to the axles, all the nominal car's). Baker's yaw moment ``M_z = s (rho/2) A_S d_e
C_Y(phi) U_r^2`` is linear in the same two regressors, with other coefficients, so
``a F_y - M_z = sum_k theta_k g_k`` with ``theta_k = (rho/2) A_S (a c_k - d_e e_k)``, ``e_k``
the linearised ``C_Y``'s. The transfer is then ``T(w) = -i w U / ((a + b) C_r)`` (signed so
that ``R''_est = R'' - sum_k theta_k h_k`` as on the rail), and the fit is the rail's. The
nominal ``U``, ``a``, ``b`` and ``C_r`` only scale ``h_k`` (the fit absorbs a scale error in
``theta``), so the compensation on tyres does not depend on the car's parameters at all; it
assumes a constant speed over the pass (a speed that varies within it scales the transfer
with it, not modelled).

The anemometer's readings (20 Hz) are linearly interpolated to the IMU's stamps. Its noise
(1.5 % rms of 28 m/s, white) enters the regressors; least squares then underestimates
``theta`` slightly (errors in variables: by the noise's share of the regressors' power in
the band, a few percent).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sim_core.identify.errors import IdentifyError, SpectrumInputError
from sim_core.identify.vehicle_removal import (
    ContactRecoveryConfig,
    LateralContactModel,
    band_weight,
    detrended,
)


@dataclass(frozen=True)
class WindCompensation:
    """The compensated contact acceleration and the fit behind it.

    Attributes:
        acceleration_mps2: ``R''_est + sum_k theta_k h_k`` (K,), m/s^2.
        coefficients: ``theta_k`` (2,): N / (m/s)^2 on the rail (``(rho/2) A_S c_k``),
            N m / (m/s)^2 on tyres (``(rho/2) A_S (a c_k - d_e e_k)``).
        removed_fraction: the share of the recovered signal's power that the fit removed.
    """

    acceleration_mps2: NDArray[np.float64]
    coefficients: NDArray[np.float64]
    removed_fraction: float


def side_force_regressors(
    relative_body_mps: ArrayLike,
    roll_rate_rps: ArrayLike | None = None,
    mast_height_m: float = 0.0,
) -> NDArray[np.float64]:
    """``(g_0, g_1)`` (K, 2) of the module docstring from the relative air velocity (K, 3).

    With ``roll_rate_rps`` (K,), the head's sway ``-z_m phi'`` (a mast ``mast_height_m`` above
    the mass centre) is taken out of ``r_l`` first: the load acts at the body, whose own
    rotation is not wind.
    """
    r = np.asarray(relative_body_mps, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != 3:
        raise SpectrumInputError(f"relative air velocity must be (K, 3), got {r.shape}")
    forward = r[:, 0]
    left = r[:, 1].copy()
    if roll_rate_rps is not None:
        left -= mast_height_m * np.asarray(roll_rate_rps, dtype=np.float64)
    speed2 = forward**2 + left**2
    yaw = np.arctan2(np.abs(left), -forward)
    side = np.where(left < 0.0, -1.0, 1.0)
    g0 = side * speed2
    g1 = g0 * (yaw - float(np.mean(yaw)))
    return np.column_stack([g0, g1])


def side_force_transfer(
    frequency_hz: NDArray[np.float64],
    model: LateralContactModel,
    speed_mps: float | None = None,
) -> NDArray[np.complex128]:
    """``T(w)`` of the module docstring: the recovered contact acceleration's residual per
    unit of the side-force regressors' combination, signed ``R''_est = R'' - T (theta . G)``.

    On the rail ``w^2 / D(w)``; on tyres (``model.tyre``) ``-i w U / ((a + b) C_r)`` with
    ``U = speed_mps``, m/s.

    Raises:
        IdentifyError: a car on tyres without a positive speed.
    """
    f = np.asarray(frequency_hz, dtype=np.float64)
    w = 2.0 * np.pi * f
    tyre = model.tyre
    if tyre is None:
        return np.asarray(w**2 / model.impedance(f), dtype=np.complex128)
    if speed_mps is None or not speed_mps > 0.0:
        raise IdentifyError(
            "the wind compensation of a car on tyres needs the odometry's speed, "
            f"got {speed_mps!r}"
        )
    scale = speed_mps / ((tyre.front_m + tyre.rear_m) * tyre.rear_cornering_nprad)
    return np.asarray(-1j * w * scale, dtype=np.complex128)


def filtered_regressors(
    regressors: NDArray[np.float64],
    sample_rate_hz: float,
    model: LateralContactModel,
    config: ContactRecoveryConfig | None = None,
    speed_mps: float | None = None,
) -> NDArray[np.float64]:
    """``h_k = IFFT(T G_k W)`` (K, n) with the recovery's detrending, padding and band
    (``T``: :func:`side_force_transfer`; ``speed_mps`` on tyres)."""
    cfg = ContactRecoveryConfig() if config is None else config
    g = np.asarray(regressors, dtype=np.float64)
    n = g.shape[0]
    nfft = 1 << int(np.ceil(np.log2(cfg.pad_factor * n)))
    f = np.asarray(np.fft.rfftfreq(nfft, d=1.0 / sample_rate_hz), dtype=np.float64)
    response = side_force_transfer(f, model, speed_mps) * band_weight(
        f, cfg.low_cut_hz, cfg.high_cut_hz
    )
    out = np.empty_like(g)
    for k in range(g.shape[1]):
        spectrum = np.fft.rfft(detrended(g[:, k]), nfft) * response
        out[:, k] = np.fft.irfft(spectrum, nfft)[:n]
    return out


def compensate_wind(
    contact_acceleration_mps2: ArrayLike,
    regressors: NDArray[np.float64],
    sample_rate_hz: float,
    model: LateralContactModel,
    config: ContactRecoveryConfig | None = None,
    speed_mps: float | None = None,
    *,
    weights: NDArray[np.float64] | None = None,
) -> WindCompensation:
    """Fit ``theta`` by least squares and add ``sum_k theta_k h_k`` back (module docstring).

    Args:
        contact_acceleration_mps2: the recovery's output (K,) (``F_y`` set to zero).
        regressors: :func:`side_force_regressors` at the same stamps (K, n).
        sample_rate_hz: Hz.
        model: the estimator's (nominal) sway equation of the car.
        config: the recovery's band and padding (the same as the recovery used).
        speed_mps: the odometry's speed the recovery used, m/s (a car on tyres only).
        weights: (K,) in [0, 1], each sample's weight in the fit (the IMU's gaps gated out,
            :func:`~sim_core.identify.gating.gap_gate`); default all 1.

    Raises:
        IdentifyError: a car on tyres without a positive speed.
    """
    y = np.asarray(contact_acceleration_mps2, dtype=np.float64)
    if regressors.shape[0] != y.size:
        raise SpectrumInputError(
            f"{regressors.shape[0]} regressor samples for {y.size} IMU samples"
        )
    h = filtered_regressors(regressors, sample_rate_hz, model, config, speed_mps)
    # R''_est = deck - h theta: minimise |R''_est + h theta|^2
    root = None if weights is None else np.sqrt(np.asarray(weights, dtype=np.float64))
    if root is not None and root.shape != y.shape:
        raise SpectrumInputError(f"{root.size} weights for {y.size} IMU samples")
    hw = h if root is None else h * root[:, None]
    yw = y if root is None else y * root
    scale = np.linalg.norm(hw, axis=0)
    scale[scale == 0.0] = 1.0
    theta_scaled, *_ = np.linalg.lstsq(hw / scale, -yw, rcond=None)
    theta = theta_scaled / scale
    out = y + h @ theta
    w = np.ones_like(y) if weights is None else np.asarray(weights, dtype=np.float64)
    power = float(np.sum(w * y**2))
    removed = 1.0 - float(np.sum(w * out**2)) / power if power > 0.0 else 0.0
    return WindCompensation(
        acceleration_mps2=np.asarray(out, dtype=np.float64),
        coefficients=np.asarray(theta, dtype=np.float64),
        removed_fraction=removed,
    )
