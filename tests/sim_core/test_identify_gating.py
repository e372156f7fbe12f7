"""The IMU's gaps gated out of the spectra (sim_core.identify.gating and its users)."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.identify.averaging import AveragingConfig, average_psd
from sim_core.identify.errors import SpectrumInputError
from sim_core.identify.gating import MARGIN_S, RAMP_S, gap_gate
from sim_core.identify.wind_compensation import compensate_wind, filtered_regressors
from sim_core.sensors.resample import gap_mask, uniform_grid

RATE_HZ = 200.0
NS = 1_000_000_000


def _stamps(n: int, lost: slice | list[slice]) -> tuple[np.ndarray, np.ndarray]:
    """True sample times (n,) ns at RATE_HZ and the received ones (those in ``lost`` not)."""
    t = np.round(np.arange(n) * NS / RATE_HZ).astype(np.int64)
    keep = np.ones(n, dtype=bool)
    for cut in lost if isinstance(lost, list) else [lost]:
        keep[cut] = False
    return t, keep


def test_the_gap_mask_marks_exactly_the_grid_points_a_gap_bridged() -> None:
    t, keep = _stamps(2000, slice(700, 760))
    grid, rate, _ = uniform_grid(t[keep], np.zeros(int(keep.sum())))
    assert rate == RATE_HZ
    mask = gap_mask(t[keep], grid, rate)
    assert np.array_equal(np.flatnonzero(mask), np.arange(700, 760))
    # jitter of a fraction of a period is not a gap
    rng = np.random.default_rng(3)
    jittered = t + np.round(rng.normal(0.0, 0.1 * NS / RATE_HZ, t.size)).astype(np.int64)
    assert not gap_mask(jittered, t, RATE_HZ).any()


def test_the_gate_is_zero_over_the_gap_and_its_margin_and_one_beyond_the_ramp() -> None:
    gap = np.zeros(2000, dtype=bool)
    gap[1000:1020] = True
    g = gap_gate(gap, RATE_HZ)
    margin, ramp = round(MARGIN_S * RATE_HZ), round(RAMP_S * RATE_HZ)
    assert np.all(g[1000 - margin : 1020 + margin] == 0.0)
    assert np.all(g[: 1000 - margin - ramp] == 1.0) and np.all(g[1020 + margin + ramp :] == 1.0)
    edge = g[1000 - margin - ramp + 1 : 1000 - margin]
    assert np.all(np.diff(edge) <= 0.0) and edge.min() > 0.0 and edge.max() < 1.0
    assert np.array_equal(gap_gate(np.zeros(50, dtype=bool), RATE_HZ), np.ones(50))
    with pytest.raises(SpectrumInputError):
        gap_gate(gap, 0.0)


def _bumped_record(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 0.6 Hz sine in white noise, 60 s, with three 'bridged gaps' replaced by a large
    residual bump (what an uncancelled car motion leaves), and the gate of those gaps."""
    rng = np.random.default_rng(seed)
    n = round(60.0 * RATE_HZ)
    time_s = np.arange(n) / RATE_HZ
    clean = 1e-3 * np.sin(2 * np.pi * 0.6 * time_s) + 2e-3 * rng.standard_normal(n)
    gap = np.zeros(n, dtype=bool)
    bumped = clean.copy()
    for start_s in (9.0, 23.5, 41.0):
        a, b = round(start_s * RATE_HZ), round((start_s + 0.45) * RATE_HZ)
        gap[a:b] = True
        bumped[a:b] += 0.09 * np.hanning(b - a)
    return clean, bumped, gap_gate(gap, RATE_HZ)


def test_a_gated_window_estimates_the_psd_the_bump_would_ruin() -> None:
    cfg = AveragingConfig(window_s=12.0, overlap_fraction=0.5)
    clean, bumped, gate = _bumped_record(1)
    truth = average_psd([[clean]], RATE_HZ, cfg)
    ruined = average_psd([[bumped]], RATE_HZ, cfg)
    gated = average_psd([[bumped]], RATE_HZ, cfg, gates=[[gate]])
    band = (truth.frequency_hz > 0.3) & (truth.frequency_hz < 2.0)
    peak = int(np.argmax(np.where(band, truth.psd, 0.0)))
    # the bump's broadband power dwarfs the sine's off the peak; gated, the floor is restored
    off = band & (np.abs(truth.frequency_hz - 0.6) > 0.2)
    assert np.median(ruined.psd[off]) > 30 * np.median(truth.psd[off])
    assert np.median(gated.psd[off]) < 2.0 * np.median(truth.psd[off])
    # and the peak's density is that of the ungapped record, within the gate's leakage
    assert gated.psd[peak] == pytest.approx(truth.psd[peak], rel=0.2)
    assert gated.n_windows == truth.n_windows
    # no gate (or an all-ones gate) is the plain average, bit for bit
    ones = average_psd([[clean]], RATE_HZ, cfg, gates=[[np.ones(clean.size)]])
    assert np.array_equal(ones.psd, truth.psd)


def test_a_window_that_is_mostly_gap_is_dropped() -> None:
    cfg = AveragingConfig(window_s=12.0, overlap_fraction=0.5)
    clean, _, _ = _bumped_record(2)
    gate = np.ones(clean.size)
    gate[: round(20.0 * RATE_HZ)] = 0.0  # the first 20 s lost: the windows inside it go
    gated = average_psd([[clean]], RATE_HZ, cfg, gates=[[gate]])
    full = average_psd([[clean]], RATE_HZ, cfg)
    assert gated.n_windows < full.n_windows
    assert gated.window_start_s.min() >= 20.0 - 0.5 * 12.0
    with pytest.raises(SpectrumInputError):
        average_psd([[clean]], RATE_HZ, cfg, gates=[[gate[:-1]]])


def test_the_wind_fit_weighted_by_the_gate_ignores_the_gap() -> None:
    class _Model:  # only the impedance enters filtered_regressors (a car on the rail)
        tyre = None

        @staticmethod
        def impedance(f_hz: np.ndarray) -> np.ndarray:
            return (2.0e5 + 2j * np.pi * f_hz * 4.0e3).astype(np.complex128)

    model = _Model()
    rng = np.random.default_rng(5)
    clean, bumped, gate = _bumped_record(3)
    regressors = 400.0 + 20.0 * rng.standard_normal((clean.size, 2)).cumsum(axis=0) / 50.0
    h = filtered_regressors(regressors, RATE_HZ, model)  # type: ignore[arg-type]
    theta = np.array([-0.8, 0.3])
    recovered_clean = clean - h @ theta
    recovered = bumped - h @ theta
    plain = compensate_wind(recovered, regressors, RATE_HZ, model)  # type: ignore[arg-type]
    weighted = compensate_wind(
        recovered,
        regressors,
        RATE_HZ,
        model,  # type: ignore[arg-type]
        weights=gate,
    )
    exact = compensate_wind(recovered_clean, regressors, RATE_HZ, model)  # type: ignore[arg-type]
    err_plain = np.abs(plain.coefficients - theta) / np.abs(theta)
    err_weighted = np.abs(weighted.coefficients - theta) / np.abs(theta)
    assert np.max(err_weighted) < 0.5 * np.max(err_plain)
    assert weighted.coefficients == pytest.approx(exact.coefficients, rel=0.05)
