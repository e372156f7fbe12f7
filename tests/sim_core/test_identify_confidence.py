"""Peak confidence (SNR, prominence, stability, status) and frequency change detection."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import ttest_ind_from_stats

from sim_core.errors import ConfigError
from sim_core.identify.averaging import AveragingConfig, average_psd
from sim_core.identify.confidence import (
    ChangeConfig,
    ConfidenceConfig,
    FrequencyEstimate,
    assess_peaks,
    detect_change,
    jackknife_frequency,
    local_floor_psd,
    noise_floor_psd,
    snr_threshold_db,
)
from sim_core.identify.errors import IdentifyError, SpectrumInputError

RATE_HZ = 50.0


def record(duration_s: float, f_hz: float, amplitude: float, sigma: float, seed: int):
    rng = np.random.default_rng(seed)
    t = np.arange(round(duration_s * RATE_HZ)) / RATE_HZ
    return amplitude * np.sin(2 * np.pi * f_hz * t + 0.7 * seed) + sigma * rng.standard_normal(
        t.size
    )


def test_noise_floor_is_the_density_for_one_and_many_windows() -> None:
    sigma = 0.1
    density = 2 * sigma**2 / RATE_HZ
    band = (0.5, 24.0)
    cfg = AveragingConfig(window_s=40.0, band_low_hz=band[0], band_high_hz=band[1])
    one = average_psd([[record(40.0, 1.0, 0.0, sigma, seed=5)]], RATE_HZ, cfg)
    assert one.n_windows == 1
    assert noise_floor_psd(one) == pytest.approx(density, rel=0.12)
    # the plain median of one periodogram is ln 2 of the mean: the correction matters
    assert np.median(one.psd[one.band_mask()]) < 0.8 * density
    many = average_psd([[record(40.0, 1.0, 0.0, sigma, seed=s)] for s in range(20)], RATE_HZ, cfg)
    assert noise_floor_psd(many) == pytest.approx(density, rel=0.05)


def test_a_steady_tone_is_confirmed_with_the_expected_snr() -> None:
    amplitude, sigma = 0.02, 0.05
    cfg = AveragingConfig(window_s=12.0, peak_count=1)
    passes = [[record(25.5, 0.66, amplitude, sigma, seed=s)] for s in range(6)]
    avg = average_psd(passes, RATE_HZ, cfg)
    (peak,) = assess_peaks(avg)
    assert peak.frequency_hz == pytest.approx(0.66, abs=0.005)
    # tone PSD at its bin A^2 / (2 ENBW) over the white floor 2 sigma^2 / fs
    expected_db = 10 * np.log10(amplitude**2 / (2 * avg.enbw_hz) / (2 * sigma**2 / RATE_HZ))
    assert peak.snr_db == pytest.approx(expected_db, abs=1.5)
    assert peak.n_windows == 18 and peak.support > 0.9
    assert peak.spread_hz < 0.02
    assert peak.prominence_db > 10.0
    assert peak.status == "confirmed" and peak.confirmed


def test_a_local_floor_reads_a_coloured_band_where_the_band_median_does_not() -> None:
    """White noise of sigma 0.02 below 1.4 Hz and ten times the density above it (a car's
    removal residual on the lateral channel), a 0.7 Hz tone: the band's median sits in the
    loud part and understates the tone's SNR by about 10 dB; the median within 0.4 Hz of it
    (its main lobe left out) reads the quiet floor, so the tone's SNR is within 1.5 dB of
    the closed form A^2 / (2 ENBW) over 2 sigma^2 / fs. A half-width of 0 is the band's."""
    from scipy.signal import butter, sosfiltfilt

    rng = np.random.default_rng(3)
    cfg = AveragingConfig(window_s=12.0, peak_count=4, band_low_hz=0.3, band_high_hz=2.0)
    high = butter(6, 1.4, "highpass", fs=RATE_HZ, output="sos")
    passes = []
    for seed in range(8):
        quiet = record(25.5, 0.7, 0.01, 0.02, seed=seed)
        passes.append([quiet + sosfiltfilt(high, 0.2 * rng.standard_normal(quiet.size))])
    avg = average_psd(passes, RATE_HZ, cfg)
    tone = [p for p in avg.peaks() if abs(p.frequency_hz - 0.7) < 0.02]
    (band_peak,) = assess_peaks(avg, tone)
    (local_peak,) = assess_peaks(avg, tone, ConfidenceConfig(floor_halfwidth_hz=0.4))
    expected_db = 10 * np.log10(0.01**2 / (2 * avg.enbw_hz) / (2 * 0.02**2 / RATE_HZ))
    assert local_peak.snr_db == pytest.approx(expected_db, abs=1.5)
    assert band_peak.snr_db < local_peak.snr_db - 6.0
    floor = noise_floor_psd(avg)
    assert local_floor_psd(avg, 0.7, 0.0, floor) == floor
    assert local_floor_psd(avg, 0.7, 0.4, floor) < 0.3 * floor


def test_noise_peaks_and_wandering_peaks_stay_tentative() -> None:
    cfg = AveragingConfig(window_s=12.0, peak_count=2)
    noise = average_psd([[record(25.5, 1.0, 0.0, 0.05, seed=s)] for s in range(6)], RATE_HZ, cfg)
    assessed = assess_peaks(noise)
    assert len(assessed) == 2
    assert all(p.status == "tentative" for p in assessed)
    assert all(p.snr_db < 8.0 for p in assessed)
    # a strong peak whose frequency wanders from pass to pass is not stable
    wander = [[record(25.5, f, 0.05, 0.01, seed=s)] for s, f in enumerate([0.60, 0.66, 0.72])]
    avg = average_psd(wander, RATE_HZ, cfg.replace(peak_count=1))
    (peak,) = assess_peaks(avg, config=ConfidenceConfig(near_hz=0.1))
    assert peak.snr_db > 15.0
    assert peak.spread_hz > 0.04
    assert peak.status == "tentative"
    # too few windows: tentative whatever the SNR
    single = average_psd([[record(12.0, 0.66, 0.05, 0.01, seed=1)]], RATE_HZ, cfg)
    assert single.n_windows == 1
    assert all(p.status == "tentative" for p in assess_peaks(single))


def test_snr_threshold_follows_the_false_alarm_rate_of_the_average() -> None:
    cfg = AveragingConfig(window_s=12.0)  # 0.3-2 Hz: 1.7 Hz / (1/12 Hz) = 20 bins
    one = average_psd([[record(12.0, 0.66, 0.05, 0.01, seed=1)]], RATE_HZ, cfg)
    # one window: exponential noise bins, P(max of 20 > q) = 1 % for q = -ln(0.01 / 20)
    expected = 10 * np.log10(-np.log(0.01 / 20))
    strict = ConfidenceConfig(min_snr_db=0.0)
    assert snr_threshold_db(one, strict) == pytest.approx(expected, rel=1e-9)
    assert snr_threshold_db(one) == pytest.approx(expected)  # 8.8 dB > the 6 dB minimum
    many = average_psd([[record(25.5, 1.0, 0.0, 0.05, seed=s)] for s in range(6)], RATE_HZ, cfg)
    assert snr_threshold_db(many, strict) < 6.0
    assert snr_threshold_db(many) == 6.0
    (peak, *_) = assess_peaks(many)
    assert peak.snr_threshold_db == 6.0


def test_change_detection_matches_welchs_t_test() -> None:
    before = FrequencyEstimate(1.000, 0.010, 10)
    after = FrequencyEstimate(0.990, 0.012, 8)
    change = detect_change(before, after)
    reference = ttest_ind_from_stats(0.990, 0.012, 8, 1.000, 0.010, 10, equal_var=False)
    assert change.shift_hz == pytest.approx(-0.010)
    assert change.shift_percent == pytest.approx(-1.0)
    assert change.z_score == pytest.approx(reference.statistic)
    assert change.p_value == pytest.approx(reference.pvalue)
    assert not change.significant  # p about 0.08 at the 0.01 level
    assert detect_change(before, after, ChangeConfig(significance_level=0.1)).significant
    strong = detect_change(before, FrequencyEstimate(0.97, 0.01, 10))
    assert strong.significant and strong.p_value < 1e-5
    gated = detect_change(
        before, FrequencyEstimate(0.97, 0.01, 10), ChangeConfig(min_shift_fraction=0.05)
    )
    assert not gated.significant


def test_change_detection_edge_cases() -> None:
    exact = detect_change(FrequencyEstimate(1.0, 0.0, 3), FrequencyEstimate(1.01, 0.0, 3))
    assert exact.z_score == np.inf and exact.significant
    same = detect_change(FrequencyEstimate(1.0, 0.0, 3), FrequencyEstimate(1.0, 0.0, 3))
    assert same.z_score == 0.0 and not same.significant
    one_each = detect_change(FrequencyEstimate(1.0, 0.01, 1), FrequencyEstimate(1.03, 0.01, 1))
    assert one_each.dof == np.inf
    assert one_each.z_score == pytest.approx(0.03 / np.sqrt(2e-4))
    samples = FrequencyEstimate.from_samples([0.65, 0.66, np.nan, 0.67])
    assert samples.count == 3
    assert samples.frequency_hz == pytest.approx(0.66)
    assert samples.spread_hz == pytest.approx(0.01)
    assert samples.standard_error_hz == pytest.approx(0.01 / np.sqrt(3))
    with pytest.raises(SpectrumInputError):
        FrequencyEstimate(0.66, -0.1, 3)
    with pytest.raises(SpectrumInputError):
        FrequencyEstimate(0.66, 0.01, 0)


def test_the_jackknife_of_a_mean_is_its_standard_error() -> None:
    values = np.array([0.651, 0.66, 0.655, 0.671, 0.662])
    n = values.size
    leave_one_out = (values.sum() - values) / (n - 1)
    estimate = FrequencyEstimate.from_jackknife(values.mean(), leave_one_out)
    assert estimate.count == n
    assert estimate.frequency_hz == pytest.approx(values.mean())
    assert estimate.standard_error_hz == pytest.approx(np.std(values, ddof=1) / np.sqrt(n))
    with pytest.raises(IdentifyError):
        FrequencyEstimate.from_jackknife(0.66, [0.66])
    with pytest.raises(IdentifyError):
        FrequencyEstimate.from_jackknife(0.66, [0.66, np.nan])


def campaign(f_hz: float, seed: int, passes: int = 6) -> list:
    """Per-pass averaged spectra of a noisy tone whose frequency wanders 1 % from pass to
    pass (as with temperature), 25 s per pass."""
    rng = np.random.default_rng(seed)
    cfg = AveragingConfig(window_s=12.0, band_low_hz=0.3, band_high_hz=1.0, peak_count=1)
    out = []
    for p in range(passes):
        f_pass = f_hz * (1.0 + 0.01 * rng.standard_normal())
        out.append(average_psd([[record(25.0, f_pass, 0.05, 0.05, seed * 100 + p)]], RATE_HZ, cfg))
    return out


def test_a_campaigns_frequency_and_its_jackknife_error() -> None:
    before = jackknife_frequency(campaign(0.66, 1), 0.66)
    assert before.frequency_hz == pytest.approx(0.66, rel=0.02)
    # about the pass-to-pass wander over sqrt(6): 1 % / 2.4, within a factor of three
    assert 0.0014 < before.standard_error_hz / 0.66 < 0.013
    same = detect_change(before, jackknife_frequency(campaign(0.66, 2), 0.66))
    assert not same.significant
    lower = detect_change(before, jackknife_frequency(campaign(0.66 * 0.96, 3), 0.66))
    assert lower.significant and lower.shift_percent == pytest.approx(-4.0, abs=1.5)
    with pytest.raises(IdentifyError):
        jackknife_frequency(campaign(0.66, 4, passes=1), 0.66)
    with pytest.raises(SpectrumInputError):
        jackknife_frequency(campaign(0.66, 4), 0.66, window_fraction=0.0)


@pytest.mark.parametrize(
    ("cls", "changes"),
    [
        (ConfidenceConfig, {"min_support": 1.5}),
        (ConfidenceConfig, {"near_hz": 0.0}),
        (ChangeConfig, {"significance_level": 0.0}),
        (ChangeConfig, {"min_shift_fraction": -1.0}),
    ],
)
def test_bad_settings_are_refused(cls: type, changes: dict) -> None:
    with pytest.raises(ConfigError):
        cls(**changes)
