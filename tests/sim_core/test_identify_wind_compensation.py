"""The car's response to the wind on its body, taken out with the roof anemometer
(sim_core.identify.wind_compensation) and in the online estimator."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import welch

from sim_core.identify.errors import IdentifyError
from sim_core.identify.nominal_car import CarModelTolerance, estimator_scenario, perturbed_car
from sim_core.identify.tracker import OnlineEstimator
from sim_core.identify.vehicle_removal import LateralContactModel, recover_from_crossing
from sim_core.identify.wind_compensation import (
    compensate_wind,
    filtered_regressors,
    side_force_regressors,
)
from sim_core.scenario import from_dict, preset
from sim_core.vbi.simulate import default_estimator_config, feed_crossing, run_crossing

RATE_HZ = 200.0


def test_the_side_force_regressors_follow_bakers_form_and_its_sign() -> None:
    r = np.array([[-20.0, 20.0, 0.0], [-20.0, -20.0, 0.0], [-20.0, 10.0, 0.0]])
    g = side_force_regressors(r)
    assert g[:, 0] == pytest.approx([800.0, -800.0, 500.0])  # s U_r^2, s = sign(r_l)
    yaw = np.arctan2(np.abs(r[:, 1]), -r[:, 0])
    assert g[:, 1] == pytest.approx(g[:, 0] * (yaw - yaw.mean()))
    # the head's sway from the body's roll is not wind: taken out with the gyro
    rolled = side_force_regressors(r[:1] + np.array([0.0, 0.19, 0.0]), np.array([0.1]), 1.9)
    assert rolled == pytest.approx(side_force_regressors(r[:1]))


def test_a_known_load_is_fitted_and_removed_leaving_the_deck_tone() -> None:
    rng = np.random.default_rng(3)
    model = LateralContactModel.from_scenario(preset("kph"))
    n = 6000
    t = np.arange(n) / RATE_HZ
    gusts = np.cumsum(rng.standard_normal((n, 3)), axis=0) * 0.05  # red, broadband
    relative = np.column_stack([-20.0 + gusts[:, 0], 20.0 + gusts[:, 1], gusts[:, 2]])
    g = side_force_regressors(relative)
    h = filtered_regressors(g, RATE_HZ, model)
    theta = np.array([1.6, 4.0])
    deck = 2e-3 * np.sin(2 * np.pi * 1.15 * t)
    measured = deck - h @ theta
    out = compensate_wind(measured, g, RATE_HZ, model)
    assert out.coefficients == pytest.approx(theta, rel=0.05)
    middle = slice(n // 5, -n // 5)  # the recovery's end transients aside
    assert np.std(out.acceleration_mps2[middle] - deck[middle]) < 0.1 * np.std(deck)
    assert out.removed_fraction > 0.5


def _tyre_model() -> LateralContactModel:
    base = preset("kph")
    model = LateralContactModel.from_scenario(
        base.replace(test_car=base.test_car.replace(lateral="tyre"))
    )
    assert model.tyre is not None
    return model


def test_on_tyres_the_transfer_is_the_rear_axles_minus_u_over_a_plus_b_c_r_times_d_dt() -> None:
    """A side-force combination g enters the rear axle's recovered deck velocity as
    ``U g / ((a + b) C_r)`` (the module docstring), so its acceleration residual is minus
    that scale times dg/dt, in the band: checked on an in-band tone against the closed form."""
    model = _tyre_model()
    tyre = model.tyre
    assert tyre is not None
    speed = 20.0
    n = 8000
    t = np.arange(n) / RATE_HZ
    f_hz = 1.0
    g = np.column_stack([np.sin(2 * np.pi * f_hz * t), np.zeros(n)])
    h = filtered_regressors(g, RATE_HZ, model, speed_mps=speed)
    scale = speed / ((tyre.front_m + tyre.rear_m) * tyre.rear_cornering_nprad)
    expected = -scale * 2 * np.pi * f_hz * np.cos(2 * np.pi * f_hz * t)
    middle = slice(n // 4, -n // 4)
    assert np.max(np.abs(h[middle, 0] - expected[middle])) < 0.02 * np.max(np.abs(expected))
    with pytest.raises(IdentifyError, match="speed"):
        filtered_regressors(g, RATE_HZ, model)


def test_on_tyres_a_known_load_is_fitted_and_removed_leaving_the_deck_tone() -> None:
    """The rear axle's residual of a gusty side force is tens of times the deck's motion
    (the seed's figures: U (a F_y - M_z) / ((a + b) C_r)); the fit finds its two
    coefficients and leaves the deck's tone."""
    rng = np.random.default_rng(3)
    model = _tyre_model()
    speed = 20.0
    n = 6000
    t = np.arange(n) / RATE_HZ
    gusts = np.cumsum(rng.standard_normal((n, 3)), axis=0) * 0.05  # red, broadband
    relative = np.column_stack([-20.0 + gusts[:, 0], 20.0 + gusts[:, 1], gusts[:, 2]])
    g = side_force_regressors(relative)
    h = filtered_regressors(g, RATE_HZ, model, speed_mps=speed)
    # a F_y - M_z per regressor: a = 1.2 m times (rho/2) A_S c_k less (rho/2) A_S d_e e_k
    theta = np.array([1.2 * 3.2 - 0.1, 1.2 * 7.0 - 2.0])
    deck = 2e-3 * np.sin(2 * np.pi * 0.68 * t)
    residual = -h @ theta
    assert np.std(residual) > 10.0 * np.std(deck)
    out = compensate_wind(deck + residual, g, RATE_HZ, model, speed_mps=speed)
    assert out.coefficients == pytest.approx(theta, rel=0.02)
    middle = slice(n // 5, -n // 5)  # the recovery's end transients aside
    assert np.std(out.acceleration_mps2[middle] - deck[middle]) < 0.1 * np.std(deck)
    assert out.removed_fraction > 0.99
    # the rail's transfer does not take it out
    rail = LateralContactModel.from_scenario(preset("kph"))
    wrong = compensate_wind(deck + residual, g, RATE_HZ, rail).acceleration_mps2
    assert np.std(wrong[middle] - deck[middle]) > 3.0 * np.std(deck)


def test_the_nominal_car_is_drawn_within_its_tolerance_per_seed() -> None:
    car = preset("kph").test_car
    tolerance = CarModelTolerance()
    draws = [perturbed_car(car, np.random.default_rng(s), tolerance) for s in range(200)]
    mass = np.array([d.mass_kg / car.mass_kg for d in draws])
    k = np.array([d.lateral_stiffness_npm / car.lateral_stiffness_npm for d in draws])
    c = np.array([d.lateral_damping_nspm / car.lateral_damping_nspm for d in draws])
    assert np.all(np.abs(mass - 1) <= 0.05) and np.ptp(mass) > 0.08
    assert np.all(np.abs(k - 1) <= 0.15) and np.ptp(k) > 0.25
    assert np.all(np.abs(c - 1) <= 0.30) and np.ptp(c) > 0.5
    assert draws[0].roll_inertia_kgm2 / car.roll_inertia_kgm2 == pytest.approx(mass[0])
    scenario = preset("kph", seed=4)
    believed = estimator_scenario(scenario, tolerance)
    assert believed.test_car != scenario.test_car
    assert believed == estimator_scenario(scenario, tolerance)  # seeded
    assert estimator_scenario(scenario, None) is scenario


@pytest.mark.slow
def test_on_kph_the_compensation_takes_the_cars_wind_response_out() -> None:
    """One crossing at 72 km/h in 20 m/s: with noise-free sensors the compensated contact
    response follows the deck to 15 % of its rms in 0.3-2 Hz; with the instruments'
    noise it comes closer to the deck than the uncompensated one (the accelerometer's
    white noise is then what is left).

    The noise-free run has the deck's lift and moment quasi-steady (``wind.deck.admittance
    = "quasi_steady"``): its bound is relative to the deck's lateral motion under the car,
    which Sears' admittance (the default) makes half as large (seed 1: 1.8e-3 against
    3.4e-3 m/s^2 rms in 0.3-2 Hz), while what the compensation leaves is the same (4.7e-4
    against 4.8e-4 m/s^2, from 8.4e-3 before it, mostly in 1.3-2 Hz): 0.26 of the deck's
    rms with Sears' admittance, 0.14 without."""
    quiet = from_dict(
        {
            "seed": 1,
            "sensors": {"realism": "ideal"},  # noise-free: no error process at all
            "wind": {"deck": {"admittance": "quasi_steady"}},
            "imu": {
                "accel_noise_density": 0.0,
                "gyro_noise_density": 0.0,
                "accel_bias_sigma_mps2": 0.0,
                "gyro_bias_sigma_rps": 0.0,
            },
            "anemometer": {
                "accuracy_rms_fraction": 0.0,
                "misalignment_sigma_deg": 0.0,
                "resolution_mps": 0.0,
            },
        }
    )

    def band_rms(x: np.ndarray, on: np.ndarray) -> float:
        f, p = welch(x[on], fs=RATE_HZ, nperseg=1200)
        keep = (f >= 0.3) & (f <= 2.0)
        return float(np.sqrt(np.trapezoid(p[keep], f[keep])))

    for scenario, limit in ((quiet, 0.15), (preset("kph", seed=1), None)):
        result = run_crossing(scenario)
        t = result.t_s
        removed = recover_from_crossing(result, scenario).acceleration_mps2
        wind = np.column_stack(
            [np.interp(t, result.anemometer_t_s, result.anemometer_mps[:, k]) for k in range(3)]
        )
        g = side_force_regressors(
            wind, result.imu_angular_velocity_rps[:, 0], scenario.anemometer.mount_z_m
        )
        model = LateralContactModel.from_scenario(scenario)
        compensated = compensate_wind(removed, g, RATE_HZ, model).acceleration_mps2
        deck = np.gradient(np.gradient(result.deck_lateral_m, t), t)
        on = result.on_bridge
        before = band_rms(removed - deck, on)
        after = band_rms(compensated - deck, on)
        assert after < 0.5 * before
        if limit is not None:
            assert after < limit * band_rms(deck, on)


@pytest.mark.slow
def test_on_tyres_the_compensation_takes_the_cars_wind_response_out() -> None:
    """One crossing of the car on tyres (a lane-keeping driver) at 72 km/h in 20 m/s: the
    rear axle's recovery leaves the wind's side force and yaw moment on the car as 30 times
    the deck's motion in 0.3-2 Hz (seed 1: 5.3e-2 against 1.6e-3 m/s^2 rms); the fit
    through the tyre transfer takes it out. With noise-free sensors what is left is 3 % of
    it (1.8e-3) and the coherence with the deck in 0.5-2 Hz rises from 0.11 to 0.43; with
    the ideal preset's noise (the gyro's yaw-rate noise times the speed, and the
    anemometer's 1.5 % rms, both through the recovery) 20 % (1.1e-2)."""
    from scipy.signal import coherence

    from sim_core.identify.vehicle_removal import ContactRecoveryConfig, band_weight

    base = preset("kph", seed=1)
    tyres = base.replace(
        sensors=base.sensors.replace(realism="ideal"),
        test_car=base.test_car.replace(lateral="tyre"),
        traffic=base.traffic.replace(lateral="tyre"),
    )
    quiet = tyres.replace(
        imu=tyres.imu.replace(
            accel_noise_density=0.0,
            gyro_noise_density=0.0,
            accel_bias_sigma_mps2=0.0,
            gyro_bias_sigma_rps=0.0,
        ),
        anemometer=tyres.anemometer.replace(
            accuracy_rms_fraction=0.0, misalignment_sigma_deg=0.0, resolution_mps=0.0
        ),
    )
    cfg = ContactRecoveryConfig()
    for scenario, share in ((quiet, 0.1), (tyres, 0.35)):
        result = run_crossing(scenario)
        t, on = result.t_s, result.on_bridge
        model = LateralContactModel.from_scenario(scenario)
        assert model.tyre is not None
        speed = float(np.median(result.car_speed_mps))
        removed = recover_from_crossing(result, scenario, cfg).acceleration_mps2
        wind = np.column_stack(
            [np.interp(t, result.anemometer_t_s, result.anemometer_mps[:, k]) for k in range(3)]
        )
        g = side_force_regressors(
            wind, result.imu_angular_velocity_rps[:, 0], scenario.anemometer.mount_z_m
        )
        compensated = compensate_wind(
            removed, g, RATE_HZ, model, cfg, speed_mps=speed
        ).acceleration_mps2
        # the deck's acceleration under the rear axle, a wheelbase behind the front's, banded
        u = result.deck_lateral_m
        nfft = 1 << int(np.ceil(np.log2(2 * u.size)))
        f = np.asarray(np.fft.rfftfreq(nfft, 1.0 / RATE_HZ), dtype=np.float64)
        lag_s = (model.tyre.front_m + model.tyre.rear_m) / speed
        spectrum = np.fft.rfft(u - u.mean(), nfft) * band_weight(
            f, cfg.low_cut_hz, cfg.high_cut_hz
        )
        deck = np.fft.irfft(
            -((2 * np.pi * f) ** 2) * spectrum * np.exp(-2j * np.pi * f * lag_s), nfft
        )[: u.size]

        def band_rms(x: np.ndarray, on: np.ndarray = on) -> float:
            fw, p = welch(x[on], fs=RATE_HZ, nperseg=1200)
            keep = (fw >= 0.3) & (fw <= 2.0)
            return float(np.sqrt(np.trapezoid(p[keep], fw[keep])))

        before = band_rms(removed - deck)
        assert before > 10.0 * band_rms(deck)
        assert band_rms(compensated - deck) < share * before
        if scenario is quiet:
            fc, raw = coherence(removed[on], deck[on], RATE_HZ, nperseg=1024)
            _, done = coherence(compensated[on], deck[on], RATE_HZ, nperseg=1024)
            band = (fc >= 0.5) & (fc < 2.0)
            assert np.mean(done[band]) > max(0.3, 2.0 * np.mean(raw[band]))


@pytest.mark.slow
def test_the_estimator_waits_for_the_anemometer_so_the_interleaving_does_not_matter() -> None:
    scenario = from_dict({"seed": 2})
    result = run_crossing(scenario)
    config = default_estimator_config(result, scenario)
    believed = estimator_scenario(scenario, CarModelTolerance())
    first = feed_crossing(OnlineEstimator.for_scenario(config, believed), result)

    late = OnlineEstimator.for_scenario(config, believed)  # the wind a second behind
    t_ns = np.round(result.t_s * 1e9).astype(np.int64)
    wind_ns = np.round(result.anemometer_t_s * 1e9).astype(np.int64)
    stamp_ns = result.imu_stamp_ns  # the IMU as the driver stamps it, its gaps left out
    again, j = [], 0
    for i in range(t_ns.size):
        if result.imu_received[i]:
            again += late.add_imu(
                int(stamp_ns[i]),
                result.imu_specific_force_mps2[i],
                result.imu_angular_velocity_rps[i],
            )
        if i % 4 == 0:
            again += late.add_odometry(int(t_ns[i]), float(result.x_m[i]))
        while j < wind_ns.size and wind_ns[j] <= t_ns[i] - 1_000_000_000:
            again += late.add_anemometer(int(wind_ns[j]), result.anemometer_mps[j])
            j += 1
    while j < wind_ns.size:
        again += late.add_anemometer(int(wind_ns[j]), result.anemometer_mps[j])
        j += 1
    assert [e.peaks for e in again] == [e.peaks for e in first]
    finals = [e for e in first if e.final]
    assert finals and all(e.wind_compensated for e in finals)
    calm = OnlineEstimator.for_scenario(config, believed)
    t_only = [
        e
        for i in range(t_ns.size)
        for e in calm.add_imu(
            int(t_ns[i]), result.imu_specific_force_mps2[i], result.imu_angular_velocity_rps[i]
        )
        + (calm.add_odometry(int(t_ns[i]), float(result.x_m[i])) if i % 4 == 0 else [])
    ]
    assert [e for e in t_only if e.final] and not any(e.wind_compensated for e in t_only)
