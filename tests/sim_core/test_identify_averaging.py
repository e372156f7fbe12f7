"""Welch averaging over windows, segments and passes: scaling, counts, grid and peaks."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.errors import ConfigError
from sim_core.identify.averaging import (
    AveragingConfig,
    average_psd,
    combine,
    on_bridge_segments,
)
from sim_core.identify.errors import IdentifyError

RATE_HZ = 50.0


def tone(duration_s: float, f_hz: float, amplitude: float, noise: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(round(duration_s * RATE_HZ)) / RATE_HZ
    return amplitude * np.sin(2 * np.pi * f_hz * t + 0.4) + noise * rng.standard_normal(t.size)


def resonance(duration_s: float, f_hz: float, zeta: float, seed: int) -> np.ndarray:
    """White noise through a damped oscillator (a random modal response), by bilinear IIR."""
    from scipy.signal import bilinear, lfilter

    w = 2 * np.pi * f_hz
    b, a = bilinear([w**2], [1.0, 2 * zeta * w, w**2], fs=RATE_HZ)
    rng = np.random.default_rng(seed)
    n = round(duration_s * RATE_HZ)
    x = lfilter(b, a, rng.standard_normal(n + 2000))[2000:]
    return np.asarray(x)


def test_white_noise_density_and_sine_amplitude_are_calibrated() -> None:
    sigma = 0.3
    noise = tone(400.0, 1.0, 0.0, sigma, seed=1)
    avg = average_psd([[noise]], RATE_HZ, AveragingConfig(window_s=20.0))
    band = avg.band_mask((1.0, 20.0))
    # one-sided density of white noise: 2 sigma^2 / fs
    assert np.mean(avg.psd[band]) == pytest.approx(2 * sigma**2 / RATE_HZ, rel=0.05)
    sine = tone(100.0, 0.66, 0.05, 0.0, seed=0)
    avg = average_psd([[sine]], RATE_HZ, AveragingConfig(window_s=20.0))
    (peak,) = avg.peaks(count=1)
    assert peak.frequency_hz == pytest.approx(0.66, rel=1e-3)
    assert peak.amplitude == pytest.approx(0.05, rel=0.03)


def test_window_counts_on_the_common_grid() -> None:
    cfg = AveragingConfig(window_s=12.0, overlap_fraction=0.5, min_segment_s=4.0)
    long = tone(25.5, 0.66, 0.05, 0.01, seed=2)  # windows at 0, 6, 12 s
    short = tone(6.0, 0.66, 0.05, 0.01, seed=3)  # padded, one window
    tiny = tone(3.0, 0.66, 0.05, 0.01, seed=4)  # below min_segment_s: always dropped
    avg = average_psd([[long, short], [tiny], [long]], RATE_HZ, cfg)
    assert avg.n_windows == 3 + 1 + 3
    assert avg.n_segments == 3
    assert avg.n_passes == 2
    assert list(avg.window_pass_index) == [0, 0, 0, 0, 2, 2, 2]
    assert list(avg.window_samples_used) == [600, 600, 600, 300, 600, 600, 600]
    assert list(avg.window_start_s[:3]) == pytest.approx([0.0, 6.0, 12.0])
    assert avg.nfft == 8192  # next power of two >= 8 x 600
    assert avg.frequency_hz[1] == pytest.approx(RATE_HZ / 8192)
    skipped = average_psd([[long, short]], RATE_HZ, cfg.replace(short_segment="skip"))
    assert skipped.n_windows == 3
    assert skipped.frequency_hz.shape == avg.frequency_hz.shape
    with pytest.raises(IdentifyError):
        average_psd([[tiny]], RATE_HZ, cfg)
    with pytest.raises(IdentifyError):
        average_psd([[short]], RATE_HZ, cfg.replace(short_segment="skip"))


def test_a_padded_short_segment_estimates_the_same_density() -> None:
    sigma = 0.2
    cfg = AveragingConfig(window_s=20.0, min_segment_s=5.0)
    shorts = [tone(10.0, 1.0, 0.0, sigma, seed=s) for s in range(40)]
    avg = average_psd([shorts], RATE_HZ, cfg)
    assert avg.n_windows == 40 and set(avg.window_samples_used) == {500}
    band = avg.band_mask((1.0, 20.0))
    assert np.mean(avg.psd[band]) == pytest.approx(2 * sigma**2 / RATE_HZ, rel=0.05)


def test_per_window_peaks_and_combine_equals_one_average() -> None:
    cfg = AveragingConfig(window_s=12.0, peak_count=2)
    passes = [[tone(25.5, 0.66, 0.05, 0.01, seed=s)] for s in range(3)]
    whole = average_psd(passes, RATE_HZ, cfg)
    parts = [average_psd([p], RATE_HZ, cfg) for p in passes]
    pooled = combine(*parts)
    np.testing.assert_allclose(pooled.psd, whole.psd, rtol=1e-12)
    assert pooled.n_windows == whole.n_windows == 9
    assert pooled.n_passes == 3
    assert list(pooled.window_pass_index) == list(whole.window_pass_index)
    np.testing.assert_array_equal(pooled.window_peak_frequency_hz, whole.window_peak_frequency_hz)
    assert whole.window_peak_frequency_hz.shape == (9, 2)
    near = np.nanmin(np.abs(whole.window_peak_frequency_hz - 0.66), axis=1)
    assert np.all(near < 0.01)
    silent = average_psd([[np.zeros(1000)]], RATE_HZ, cfg)  # no local maximum at all
    assert np.all(np.isnan(silent.window_peak_frequency_hz))
    other = average_psd(passes, RATE_HZ, cfg.replace(window_s=10.0))
    with pytest.raises(Exception, match="different grids"):
        combine(whole, other)


def test_averaging_passes_steadies_the_peak_of_a_random_modal_response() -> None:
    f0 = 0.66
    cfg = AveragingConfig(window_s=12.0, band_low_hz=0.3, band_high_hz=2.0, peak_count=1)
    errors_single: list[float] = []
    errors_avg: list[float] = []
    for trial in range(8):
        passes = [[resonance(25.5, f0, 0.02, seed=100 * trial + p)] for p in range(10)]
        avg = average_psd(passes, RATE_HZ, cfg)
        errors_avg.append(avg.peaks(count=1)[0].frequency_hz - f0)
        errors_single.extend(avg.window_peak_frequency_hz[:, 0] - f0)
    rms_single = float(np.sqrt(np.nanmean(np.square(errors_single))))
    rms_avg = float(np.sqrt(np.mean(np.square(errors_avg))))
    assert rms_avg < 0.5 * rms_single
    assert rms_avg < 0.01 * f0


def test_on_bridge_segments_splits_contiguous_runs() -> None:
    x = np.arange(10.0)
    mask = np.array([0, 1, 1, 0, 1, 1, 1, 0, 0, 1], dtype=bool)
    segments = on_bridge_segments(x, mask)
    assert [list(s) for s in segments] == [[1.0, 2.0], [4.0, 5.0, 6.0], [9.0]]
    assert len(on_bridge_segments(x, mask, min_samples=2)) == 2


@pytest.mark.parametrize(
    "changes",
    [
        {"band_low_hz": 2.0, "band_high_hz": 1.0},
        {"overlap_fraction": 1.0},
        {"short_segment": "trim"},
        {"window_s": 0.0},
        {"pad_factor": 0},
    ],
)
def test_bad_settings_are_refused(changes: dict) -> None:
    with pytest.raises(ConfigError):
        AveragingConfig(**changes)
