"""The online estimator: finds known tones on a synthetic crossing, whatever the interleaving;
Welch averaging over windows and passes; the car removed from a real crossing."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.errors import ConfigError
from sim_core.identify import tracker
from sim_core.identify.averaging import average_psd
from sim_core.identify.errors import IdentifyError
from sim_core.identify.nominal_car import CarModelTolerance, estimator_scenario
from sim_core.identify.tracker import EstimatorConfig, OnlineEstimator
from sim_core.scenario import preset
from sim_core.vbi.simulate import CrossingResult, run_crossing

RATE_HZ = 200.0
SPEED_MPS = 20.0
TONES_HZ = (0.67, 1.15)


def crossing(seed: int = 3, start_s: float = 0.0):
    """IMU (t_ns, f (K, 3)) and odometry (t_ns, x) of a car crossing 510 m at 20 m/s."""
    rng = np.random.default_rng(seed)
    t = start_s + np.arange(int(40.0 * RATE_HZ)) / RATE_HZ
    lateral = 0.05 * np.sin(2 * np.pi * TONES_HZ[0] * t + 0.3) + 0.03 * np.sin(
        2 * np.pi * TONES_HZ[1] * t + 1.1
    )
    force = np.zeros((t.size, 3))
    force[:, 1] = lateral + 0.01 * rng.standard_normal(t.size)
    force[:, 2] = 9.81
    t_ns = np.round(t * 1e9).astype(np.int64)
    x = -100.0 + SPEED_MPS * (t - start_s)
    odom_every = 4  # 50 Hz
    return t_ns, force, t_ns[::odom_every], x[::odom_every]


def run(estimator: OnlineEstimator, imu_first: bool, data=None):
    t_ns, force, odom_t, odom_x = data or crossing()
    out = []
    j = 0
    for i in range(t_ns.size):
        if imu_first:
            out += estimator.add_imu(int(t_ns[i]), force[i])
        while j < odom_t.size and odom_t[j] <= t_ns[i]:
            out += estimator.add_odometry(int(odom_t[j]), float(odom_x[j]))
            j += 1
        if not imu_first:
            out += estimator.add_imu(int(t_ns[i]), force[i])
    return out


# Two tones: two peaks reported (the default of four would add noise peaks, tentative).
WINDOW = EstimatorConfig(method="window", peak_count=2)
WELCH = EstimatorConfig(remove_vehicle=False, peak_count=2)


def test_final_estimate_of_a_crossing_finds_both_tones() -> None:
    estimates = run(OnlineEstimator(WINDOW), imu_first=True)
    finals = [e for e in estimates if e.final]
    assert len(finals) == 1
    final = finals[0]
    # On the deck from x = 0 to 510 m: 25.5 s of record.
    assert final.window_length_s == pytest.approx(25.5, abs=0.05)
    assert final.sample_rate_hz == pytest.approx(RATE_HZ)
    found = [p.frequency_hz for p in final.peaks]
    assert found == pytest.approx(list(TONES_HZ), rel=0.01)
    assert all(p.snr_db > 10 and p.confirmed for p in final.peaks)
    hops = [e for e in estimates if not e.final]
    assert len(hops) == 16  # one per second from 10 s of record until the car leaves
    assert np.all(np.diff([e.window_end_ns for e in hops]) == 1_000_000_000)


@pytest.mark.parametrize("config", [WINDOW, WELCH], ids=["window", "welch"])
def test_interleaving_does_not_change_the_estimates(config: EstimatorConfig) -> None:
    a = run(OnlineEstimator(config), imu_first=True)
    b = run(OnlineEstimator(config), imu_first=False)
    assert a and [(e.window_end_ns, [p.frequency_hz for p in e.peaks]) for e in a] == [
        (e.window_end_ns, [p.frequency_hz for p in e.peaks]) for e in b
    ]


@pytest.mark.parametrize("config", [WINDOW, WELCH], ids=["window", "welch"])
def test_a_jump_back_in_time_resets_and_repeats_the_result(config: EstimatorConfig) -> None:
    estimator = OnlineEstimator(config)
    first = run(estimator, imu_first=True)
    second = run(estimator, imu_first=True)  # the same stream again, as a looping replay
    assert estimator.resets == 1
    assert [e.peaks for e in first] == [e.peaks for e in second]


def test_vertical_channel_and_no_estimate_off_the_bridge() -> None:
    t_ns, force, odom_t, odom_x = crossing()
    estimates = run(
        OnlineEstimator(
            EstimatorConfig(
                channel="vertical",
                remove_vehicle=False,
                bridge_start_m=5000.0,
                bridge_end_m=6000.0,
            )
        ),
        imu_first=True,
        data=(t_ns, force, odom_t, odom_x),
    )
    assert estimates == []


@pytest.mark.parametrize(
    "changes",
    [
        {"band_low_hz": 2.0, "band_high_hz": 1.0},
        {"min_window_s": 40.0},
        {"channel": "roll"},
        {"bridge_end_m": -1.0},
    ],
)
def test_bad_settings_are_refused(changes: dict) -> None:
    with pytest.raises(ConfigError):
        EstimatorConfig(**changes)


def _passes(count: int, gap_s: float = 10.0):
    """``count`` synthetic crossings in one stream (the car back at -100 m after each)."""
    parts = [crossing(seed=3 + p, start_s=p * (40.0 + gap_s)) for p in range(count)]
    return tuple(np.concatenate([part[k] for part in parts]) for k in range(4))


def test_welch_averages_windows_and_passes_and_confirms_the_tones() -> None:
    estimates = run(OnlineEstimator(WELCH), imu_first=True, data=_passes(3))
    finals = [e for e in estimates if e.final]
    assert [e.passes_combined for e in finals] == [1, 2, 3]
    # 25.5 s on the deck: 12 s windows at 50 % overlap give 3 per crossing.
    assert [e.windows_combined for e in finals] == [3, 6, 9]
    assert all(e.window_length_s == WELCH.segment_s for e in finals)
    last = finals[-1]
    assert [p.frequency_hz for p in last.peaks] == pytest.approx(list(TONES_HZ), rel=0.01)
    assert all(p.confirmed and 0.0 < p.confidence <= 1.0 for p in last.peaks)
    # Not combining passes: every crossing stands alone.
    alone = run(
        OnlineEstimator(WELCH.replace(combine_passes=False)), imu_first=True, data=_passes(3)
    )
    assert [e.passes_combined for e in alone if e.final] == [1, 1, 1]


def test_welch_finds_a_weak_tone_that_one_window_misses() -> None:
    """A 0.0005 amplitude tone at 1.15 Hz in 0.01 white noise, five crossings: the average
    of 15 windows puts its peak within 1.5 % (not confirmed: the statistical threshold is
    strict); one crossing's single record puts its largest peak on noise (at 1.58 Hz for
    this draw; seeds 12-14 give 2.00, 1.80 and 1.09 Hz, two of them 'confirmed' by the
    window method's heuristic, while Welch stays within 1.5 % on all four)."""
    t_ns, force, odom_t, odom_x = _passes(5)
    t = t_ns / 1e9
    rng = np.random.default_rng(11)
    force[:, 1] = 0.0005 * np.sin(2 * np.pi * 1.15 * t) + 0.01 * rng.standard_normal(t.size)
    data = (t_ns, force, odom_t, odom_x)
    welch = [e for e in run(OnlineEstimator(WELCH.replace(peak_count=1)), True, data) if e.final]
    assert welch[-1].passes_combined == 5
    assert welch[-1].peaks[0].frequency_hz == pytest.approx(1.15, rel=0.015)
    single = [e for e in run(OnlineEstimator(WINDOW.replace(peak_count=1)), True, data) if e.final]
    assert single[0].peaks[0].frequency_hz != pytest.approx(1.15, rel=0.05)


def test_vehicle_removal_needs_the_car_and_its_gyro() -> None:
    with pytest.raises(IdentifyError, match="for_scenario"):
        OnlineEstimator(EstimatorConfig())
    estimator = OnlineEstimator.for_scenario(EstimatorConfig(), preset("kph"))
    assert estimator.vehicle is not None
    with pytest.raises(IdentifyError, match="angular velocity"):
        estimator.add_imu(0, np.array([0.0, 0.0, 9.81]))
    # The vertical channel needs it too (its bounce and pitch); method window does not.
    with pytest.raises(IdentifyError, match="for_scenario"):
        OnlineEstimator(EstimatorConfig.vertical())
    assert OnlineEstimator(EstimatorConfig.vertical(remove_vehicle=False)).vehicle is None
    assert OnlineEstimator(WINDOW).vehicle is None


def _final_peaks_hz(estimator: OnlineEstimator, result: CrossingResult) -> list[float]:
    """The final estimate's peaks of a crossing fed as the node feeds it (IMU specific force
    and gyro at every sample, odometry at every fourth)."""
    t_ns = np.round(result.t_s * 1e9).astype(np.int64)
    out = []
    for i in range(t_ns.size):
        out += estimator.add_imu(
            int(t_ns[i]), result.imu_specific_force_mps2[i], result.imu_angular_velocity_rps[i]
        )
        if i % 4 == 0:
            out += estimator.add_odometry(int(t_ns[i]), float(result.x_m[i]))
    return [p.frequency_hz for p in [e for e in out if e.final][-1].peaks]


@pytest.mark.slow
def test_removing_the_car_is_what_shows_the_first_lateral_mode_on_kph() -> None:
    """Ten KPH crossings (seeds 1-10), one pass each: without the car removed, the two largest
    final peaks are the car's own response (above 1 Hz) in every seed; with it and its wind
    load removed, through the estimator's own perturbed model of the car, a final peak lies
    within 5 % of the first lateral mode in some seeds. How often, and how close, is the
    Monte Carlo's to say (benchmarks/bench_estimator_quality.py, docs/estimator.md)."""
    scenario = preset("kph")
    found = 0
    for seed in range(1, 11):
        run = scenario.replace(seed=seed)
        result = run_crossing(run)
        l1 = float(result.modal_frequencies_hz[np.array(result.modal_kinds) == "lateral"][0])
        config = EstimatorConfig(bridge_end_m=result.deck_length_m)
        believed = estimator_scenario(run, CarModelTolerance())
        removed = _final_peaks_hz(OnlineEstimator.for_scenario(config, believed), result)
        raw_config = config.replace(remove_vehicle=False, peak_count=2)
        raw = _final_peaks_hz(OnlineEstimator(raw_config), result)
        assert min(raw) > 1.0, (seed, raw)
        found += min(abs(f - l1) / l1 for f in removed) < 0.05
    assert found >= 3


def _same_finals(with_hops: list, finals: list) -> None:
    """``finals`` are the final estimates among ``with_hops``, bit for bit."""
    expected = [e for e in with_hops if e.final]
    assert len(finals) == len(expected) and all(e.final for e in finals)
    for a, b in zip(expected, finals, strict=True):
        assert (a.window_start_ns, a.window_end_ns, a.peaks, a.pass_index) == (
            b.window_start_ns,
            b.window_end_ns,
            b.peaks,
            b.pass_index,
        )
        assert (a.windows_combined, a.passes_combined, a.wind_compensated) == (
            b.windows_combined,
            b.passes_combined,
            b.wind_compensated,
        )
        assert np.array_equal(a.spectrum.amplitude, b.spectrum.amplitude)


def _same_pass_spectra(a: OnlineEstimator, b: OnlineEstimator) -> None:
    assert len(a.pass_spectra) == len(b.pass_spectra)
    for x, y in zip(a.pass_spectra, b.pass_spectra, strict=True):
        assert x.n_windows == y.n_windows and np.array_equal(x.psd, y.psd)


@pytest.mark.parametrize("config", [WINDOW, WELCH], ids=["window", "welch"])
def test_without_hop_estimates_the_finals_are_the_same(config: EstimatorConfig) -> None:
    """What scoring feeds: only the finals, those of the estimator with its hop estimates
    (method window confirms a final's peaks against the last hop's)."""
    data = _passes(3)
    full, lean = OnlineEstimator(config), OnlineEstimator(config, hop_estimates=False)
    with_hops = run(full, imu_first=True, data=data)
    finals = run(lean, imu_first=True, data=data)
    assert len(finals) == 3 and len(with_hops) > 3 * 10
    _same_finals(with_hops, finals)
    _same_pass_spectra(full, lean)
    assert all(p.confirmed for e in finals for p in e.peaks)


def test_without_hop_estimates_a_failed_final_leaves_its_latest_hop() -> None:
    """A crossing whose final estimate fails (a non-finite sample after its 28 s hop) is
    combined with the next through its latest hop that gave an estimate, with or without the
    hop estimates."""
    t_ns, force, odom_t, odom_x = _passes(2)
    force[np.searchsorted(t_ns, 28_300_000_000), 1] = np.nan
    data = (t_ns, force, odom_t, odom_x)
    full, lean = OnlineEstimator(WELCH), OnlineEstimator(WELCH, hop_estimates=False)
    with_hops = run(full, imu_first=True, data=data)
    finals = run(lean, imu_first=True, data=data)
    assert [e.pass_index for e in with_hops if e.final] == [1]  # the first final failed
    assert finals[0].passes_combined == 2
    _same_finals(with_hops, finals)
    _same_pass_spectra(full, lean)


def test_without_hop_estimates_a_wind_record_cleared_after_the_last_hop_is_still_read(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The anemometer jumps back in time between a crossing's last hop and its end (its
    record cleared), and the final estimate fails (made to: a final of a car-removed record
    does not fail by itself): the crossing's average is still its last hop's, with the wind
    compensated from the record that hop had."""
    t_ns, force, odom_t, odom_x = _passes(2)
    rng = np.random.default_rng(5)
    gyro = 1e-3 * rng.standard_normal((t_ns.size, 3))
    wind_t = t_ns[::20]  # 10 Hz
    wind = np.column_stack(
        [-20.0 + rng.standard_normal(wind_t.size), 5.0 + rng.standard_normal((wind_t.size, 2))]
    )
    jump_at = int(np.searchsorted(t_ns, 30_200_000_000))  # last hop 30 s, off the deck 30.5 s
    failed: list[int] = []

    def final_fails_once(passes: list, rate_hz: float, config: object, **gated: object) -> object:
        if not failed and passes[0][0].size > 25.2 * RATE_HZ:  # pass 0's final, no hop
            failed.append(passes[0][0].size)
            raise IdentifyError("made to fail")
        return average_psd(passes, rate_hz, config, **gated)

    monkeypatch.setattr(tracker, "average_psd", final_fails_once)

    def feed(estimator: OnlineEstimator) -> list:
        failed.clear()
        out: list = []
        j = k = 0
        for i in range(t_ns.size):
            while j < wind_t.size and wind_t[j] <= t_ns[i]:
                out += estimator.add_anemometer(int(wind_t[j]), wind[j])
                j += 1
            if i == jump_at:  # one reading from 26 s before: the wind record starts again
                out += estimator.add_anemometer(int(t_ns[i]) - 26_000_000_000, wind[0])
            out += estimator.add_imu(int(t_ns[i]), force[i], gyro[i])
            while k < odom_t.size and odom_t[k] <= t_ns[i]:
                out += estimator.add_odometry(int(odom_t[k]), float(odom_x[k]))
                k += 1
        return out

    config = EstimatorConfig(peak_count=2)
    full = OnlineEstimator.for_scenario(config, preset("kph"))
    lean = OnlineEstimator.for_scenario(config, preset("kph"), hop_estimates=False)
    with_hops = feed(full)
    finals = feed(lean)
    assert [e.pass_index for e in with_hops if e.final] == [1]
    assert all(e.wind_compensated for e in with_hops if e.pass_index == 0)
    assert finals[0].passes_combined == 2
    _same_finals(with_hops, finals)
    _same_pass_spectra(full, lean)


#: The side-span tone's amplitude, m/s^2: at 0.0015 the whole crossings' average confirms it
#: in none of seeds 0-5, the side span's in five (at 0.002 the whole's already in three).
SIDE_AMPLITUDE = 0.0015


def _span_passes(seed: int, passes: int):
    """``passes`` crossings of 510 m at 20 m/s (30 s of record each, 20 s apart) whose
    lateral channel holds a 0.68 Hz tone over the whole deck and a weaker 1.15 Hz tone only
    on the first 180 m (a mode that lives on the side span), in white noise."""
    rng = np.random.default_rng(seed)
    t_all, f_all, ot_all, ox_all = [], [], [], []
    for k in range(passes):
        start_s = k * 50.0
        t = start_s + np.arange(int(30.0 * RATE_HZ)) / RATE_HZ
        x = -40.0 + SPEED_MPS * (t - start_s)
        side = (x >= 0.0) & (x < 180.0)
        lateral = (
            0.004 * np.sin(2 * np.pi * 0.68 * t + rng.uniform(0, 6.3))
            + SIDE_AMPLITUDE * side * np.sin(2 * np.pi * 1.15 * t + rng.uniform(0, 6.3))
            + 0.01 * rng.standard_normal(t.size)
        )
        force = np.zeros((t.size, 3))
        force[:, 1] = lateral
        t_ns = np.round(t * 1e9).astype(np.int64)
        t_all.append(t_ns)
        f_all.append(force)
        ot_all.append(t_ns[::4])
        ox_all.append(x[::4])
    return (
        np.concatenate(t_all),
        np.concatenate(f_all),
        np.concatenate(ot_all),
        np.concatenate(ox_all),
    )


@pytest.mark.slow
def test_a_mode_that_lives_on_one_span_is_confirmed_from_that_spans_records() -> None:
    """Averaged over whole crossings the side-span tone stays tentative (its windows'
    support is that of the side span's share of the record); averaged over the side span's
    parts alone it is confirmed, at its frequency, and the whole-deck tone stays confirmed."""
    plain = EstimatorConfig(remove_vehicle=False, peak_count=4)
    spans = plain.replace(span_breaks_m=(180.0,))
    hits = {"plain": 0, "spans": 0}
    for seed in range(6):
        data = _span_passes(seed, 6)
        for name, config in (("plain", plain), ("spans", spans)):
            estimator = OnlineEstimator(config, hop_estimates=False)
            final = [e for e in run(estimator, True, data) if e.final][-1]
            near = [p for p in final.peaks if abs(p.frequency_hz - 1.15) < 0.03]
            hits[name] += any(p.confirmed for p in near)
            assert any(p.confirmed and abs(p.frequency_hz - 0.68) < 0.02 for p in final.peaks)
    assert hits["spans"] >= 4 and hits["plain"] <= 1
    with pytest.raises(ConfigError, match="span_breaks_m"):
        EstimatorConfig(span_breaks_m=(600.0,))
