"""The ceiling method ``deck-truth`` (sim_core.campaign.deck_truth): the estimator fed the
deck's motion under the car, an oracle for scoring only."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from sim_core.campaign import load, scoring
from sim_core.campaign.deck_truth import (
    DECK_TRUTH,
    deck_acceleration_body_mps2,
    deck_truth_record,
)
from sim_core.identify import plugin
from sim_core.identify.tracker import EstimatorConfig
from sim_core.scenario import preset
from sim_core.vbi.simulate import run_crossing

CAMPAIGNS = Path(__file__).resolve().parents[2] / "campaigns"


def test_the_deck_acceleration_is_the_displacements_second_derivative_in_body_axes() -> None:
    """A 0.7 Hz sway of 1 mm and a 2 mm, 1.1 Hz heave under a car that drives to +x for 10 s
    and back: body y is map y times the driving direction (REP 103: y left of the car),
    body z is map z, each the closed form's -w^2 A sin(w t) to 5e-4 of its amplitude (the
    gradient taken twice is a 2 dt stencil: error (2 w dt)^2 / 12, 1.6e-4 at 0.7 Hz)."""
    t = np.arange(0.0, 20.0, 1.0 / 200.0)
    x = np.where(t < 10.0, 20.0 * t, 200.0 - 20.0 * (t - 10.0))
    w_y, w_z = 2 * np.pi * 0.7, 2 * np.pi * 1.1
    record = SimpleNamespace(
        t_s=t, x_m=x, deck_lateral_m=1e-3 * np.sin(w_y * t), deck_vertical_m=2e-3 * np.sin(w_z * t)
    )
    a = deck_acceleration_body_mps2(record)
    inner = (t > 0.05) & (t < 19.95) & (np.abs(t - 10.0) > 0.05)
    heading = np.where(t < 10.0, 1.0, -1.0)
    expected_y = -heading * w_y**2 * 1e-3 * np.sin(w_y * t)
    expected_z = -(w_z**2) * 2e-3 * np.sin(w_z * t)
    assert np.all(a[:, 0] == 0.0)
    np.testing.assert_allclose(a[inner, 1], expected_y[inner], atol=5e-4 * w_y**2 * 1e-3)
    np.testing.assert_allclose(a[inner, 2], expected_z[inner], atol=5e-4 * w_z**2 * 2e-3)


def _yang2004():
    base = preset("yang2004")
    solver = base.solver.replace(basis="modal", n_modes=4, dt_s=0.005, duration_s=11.5)
    return base.replace(solver=solver, test_car=base.test_car.replace(speed_mps=2.5))


def test_deck_truth_reads_both_modes_where_the_car_misses_one() -> None:
    """yang2004 at 9 km/h (quick.toml's short windows): fed the deck under the wheel, the
    estimator finds V1 and V2 within 2 %; fed the car's own record it misses V2 (the
    sprung mass's response, >10 % off). The oracle's record is the truth on a perfect
    clock: every sample received at its true time, no anemometer, gyro zero."""
    scenario = _yang2004()
    result = run_crossing(scenario)
    truth = deck_truth_record(result)
    assert np.all(truth.imu_received)
    np.testing.assert_array_equal(truth.imu_stamp_ns, np.round(result.t_s * 1e9).astype(np.int64))
    assert truth.anemometer_t_s.size == 0 and not np.any(truth.imu_angular_velocity_rps)
    assert result.imu_specific_force_mps2 is not truth.imu_specific_force_mps2
    config = EstimatorConfig.for_map(
        "vertical",
        scenario,
        band_low_hz=1.0,
        band_high_hz=10.0,
        min_window_s=4.0,
        segment_s=4.0,
        window_s=8.0,
    )
    score = scoring.score_channel(result, scenario, "vertical", config, ("estimator", DECK_TRUTH))
    oracle = score.errors[DECK_TRUTH]["last"]
    car = score.errors["estimator"]["last"]
    assert oracle[0] is not None and oracle[0] < 0.02
    assert oracle[1] is not None and oracle[1] < 0.02
    assert car[1] is None or car[1] > 0.10


def test_deck_truth_is_a_campaign_method_but_not_a_live_estimator() -> None:
    campaign = load(CAMPAIGNS / "quick.toml", score={"methods": ["estimator", DECK_TRUTH]})
    assert DECK_TRUTH in campaign.methods
    assert DECK_TRUTH in scoring.METHODS
    assert DECK_TRUTH not in plugin.BUILTINS
    with pytest.raises(plugin.PluginError):
        plugin.load(DECK_TRUTH)
