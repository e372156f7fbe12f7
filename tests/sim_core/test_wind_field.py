"""Spectral representation (eqs. 8, 10): factorisation, FFT, sampling and the acceptance."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from sim_core.wind import (
    SampledWindField,
    SpectralWindGenerator,
    WindConfig,
    WindInputError,
    WindTimeRangeError,
    band_variance,
    check_field,
    coherence,
    coherence_cholesky,
    spectrum,
)
from sim_core.wind.spectra import cell_variances

SMALL = WindConfig(
    x_end_m=40.0,
    n_points=5,
    period_s=20.0,
    sample_rate_hz=4.0,
    cutoff_hz=1.5,
    frequency_indexing="double",
)
#: The acceptance case: 50 stations 10 m apart, 600 s at 20 Hz, double-indexed.
ACCEPTANCE = WindConfig(x_end_m=490.0, n_points=50, frequency_indexing="double")
#: The single-indexed comb on the same cases.
SMALL_SINGLE = SMALL.replace(frequency_indexing="single")
ACCEPTANCE_SINGLE = ACCEPTANCE.replace(frequency_indexing="single")


def _exponential(x: np.ndarray, n: np.ndarray) -> np.ndarray:
    return np.exp(-7.0 * n[:, None, None] * np.abs(x[:, None] - x[None, :]) / 20.0)


def test_closed_form_factor_is_the_cholesky_factor_for_any_spacing() -> None:
    x = np.sort(np.random.default_rng(4).uniform(0.0, 300.0, 12))
    n = np.array([0.003, 0.05, 0.4, 2.0])
    factor = coherence_cholesky(x, n, mean_speed_mps=20.0, decay=7.0)
    gamma = _exponential(x, n)
    np.testing.assert_allclose(factor @ factor.transpose(0, 2, 1), gamma, atol=1e-13)
    np.testing.assert_allclose(factor, np.linalg.cholesky(gamma), atol=1e-10)


def test_equal_spacing_reduces_to_eq_10a() -> None:
    x = np.arange(8) * 12.5
    n = np.array([0.0, 0.07, 0.9])
    factor = coherence_cholesky(x, n, mean_speed_mps=20.0, decay=7.0)
    c = np.exp(-7.0 * n * 12.5 / 20.0)
    for k in range(n.size):
        expected = np.zeros((8, 8))
        for j in range(8):
            expected[j, 0] = c[k] ** j
            for m in range(1, j + 1):
                expected[j, m] = c[k] ** (j - m) * np.sqrt(1.0 - c[k] ** 2)
        np.testing.assert_allclose(factor[k], expected, rtol=1e-14, atol=1e-15)


def test_fft_equals_direct_double_sum() -> None:
    stations = [30.0, 0.0, 12.0, 5.0, 40.0]
    generator = SpectralWindGenerator(SMALL, np.random.default_rng(3), x_m=stations)
    assert generator.sample_count == 80
    assert generator.n_frequencies == 30
    for start in (0, 53, 1234):  # inside the first base period, across it, far beyond it
        fft = generator.component("u", start, 100)
        direct = generator.direct_sum("u", (start + np.arange(100)) * generator.dt_s)
        assert np.max(np.abs(fft - direct)) < 1e-9
        assert np.max(np.abs(direct)) > 0.5


#: Unequally spaced stations over 500 m (given unsorted) with a 10 Hz cut-off: far from
#: a point the factor falls below the truncation within a few lines, so the double comb
#: uses all three of its evaluations (full FFT, chirp-z, and the truncation).
UNEVEN_STATIONS = [0.0, 500.0, 3.0, 11.0, 40.0, 95.0, 180.0, 260.0, 330.0, 415.0, 470.0]
UNEVEN = WindConfig(
    period_s=600.0, sample_rate_hz=20.0, cutoff_hz=10.0, frequency_indexing="double"
)


def test_fast_factor_equals_the_direct_formula_on_uneven_stations() -> None:
    """Row norms and the row-normalised factor against np.exp of the outer product."""
    # dn = 1e-5 Hz: column 1's first line n = dn / N is 1e-6 Hz, where s -> 0.
    config = UNEVEN.replace(period_s=1e5, sample_rate_hz=0.004, cutoff_hz=0.002)
    for conf in (config, UNEVEN):
        generator = SpectralWindGenerator(conf, np.random.default_rng(0), x_m=UNEVEN_STATIONS)
        x = np.sort(np.asarray(UNEVEN_STATIONS))
        n_s = x.size
        columns = []
        for m in range(n_s):
            a = 7.0 * generator.frequencies_hz[m] / 20.0
            scale = np.ones_like(a) if m == 0 else np.sqrt(-np.expm1(-2.0 * a * (x[m] - x[m - 1])))
            columns.append(np.exp(-np.outer(x[m:] - x[m], a)) * scale)
        norm = np.zeros((n_s, generator.n_frequencies))
        for m, column in enumerate(columns):
            norm[m:] += column**2
        np.testing.assert_allclose(generator._row_norms(), norm, rtol=1e-13)
        if conf is config:
            assert generator.frequencies_hz[0, 0] == pytest.approx(1e-5 / n_s)
            assert columns[1][0, 0] < 0.01  # s_2 -> 0 as n -> 0
        for m, column in enumerate(columns):
            expected = column / np.sqrt(norm[m:])
            scale = generator._decay_and_scale(m)[1]
            fast = generator._scaled_exponential(m) * scale
            np.testing.assert_allclose(fast, expected, rtol=1e-12, atol=1e-250)
            np.testing.assert_allclose(fast, generator._column_factor(m), rtol=1e-12, atol=1e-250)
            part = generator._scaled_exponential(m, slice(1, 3), 7) * scale[:7]
            np.testing.assert_allclose(part, expected[1:3, :7], rtol=1e-12, atol=1e-250)


def _full_fft_reference(
    generator: SpectralWindGenerator, name: str, start: int, count: int
) -> np.ndarray:
    """The double comb evaluated as in eq. 8 by one FFT of length M per row and column:
    the direct factor (:meth:`_column_factor`), no truncation; rows sorted by x."""
    n_s, m_len, n_f = generator.n_points, generator.sample_count, generator.n_frequencies
    coefficients = generator._coefficient_table(name)  # type: ignore[arg-type]
    p = start + np.arange(count)
    out = np.zeros((n_s, count))
    for m in range(n_s):
        block = np.zeros((n_s - m, m_len), dtype=complex)
        block[:, :n_f] = generator._column_factor(m) * coefficients[m]
        series = np.fft.ifft(block, axis=1, norm="forward")[:, np.mod(p, m_len)]
        out[m:] += np.real(series * np.exp(2j * np.pi * (m + 1) * p / (n_s * m_len)))
    return out.T


@pytest.mark.parametrize(
    "start, count", [(0, 300), (11_000, 1_500), (7 * 12_000 + 5, 40), (333, 2_500)]
)
def test_double_comb_equals_the_full_fft_evaluation(start: int, count: int) -> None:
    """Chirp-z rows, truncated rows and FFT rows against one FFT per row and column, over
    spans that cross evaluation blocks and wrap the base period."""
    generator = SpectralWindGenerator(UNEVEN, np.random.default_rng(5), x_m=UNEVEN_STATIONS)
    assert generator.sample_count == 12_000
    values = generator.generate(start * generator.dt_s, count * generator.dt_s)
    for name, field_values in (("u", values.u_mps), ("w", values.w_mps)):
        reference = _full_fft_reference(generator, name, start, count)
        rms = np.sqrt(np.mean(reference**2))
        assert rms > 0.5
        assert np.max(np.abs(field_values - reference)) < 1e-13 * rms
        alone = generator.component(name, start, count)[:, generator._order]  # type: ignore[arg-type]
        assert np.max(np.abs(alone - reference)) < 1e-13 * rms
    assert generator.component("u", start, 0).shape == (0, len(UNEVEN_STATIONS))


def test_a_sample_does_not_depend_on_the_span_asked_for() -> None:
    """The double comb sums aligned blocks (``block_s``): an offline run's one span and the
    wind node's chunks give the same samples bit for bit."""
    generator = SpectralWindGenerator(UNEVEN, np.random.default_rng(2), x_m=UNEVEN_STATIONS)
    dt = generator.dt_s
    whole = generator.generate(0.0, 120.0)
    assert generator.block_s == pytest.approx(1024 * dt)
    for start, count in ((0, 614), (37, 1500), (1024, 1024), (2000, 400)):
        part = generator.generate(start * dt, count * dt)
        for name in ("u_mps", "w_mps"):
            assert np.array_equal(getattr(part, name), getattr(whole, name)[start : start + count])


@pytest.mark.parametrize("cutoff_hz", [1.5, 2.0])  # 2 Hz: the top line at Nyquist
def test_single_indexed_fft_equals_direct_sum(cutoff_hz: float) -> None:
    stations = [30.0, 0.0, 12.0, 5.0, 40.0]
    config = SMALL_SINGLE.replace(cutoff_hz=cutoff_hz)
    generator = SpectralWindGenerator(config, np.random.default_rng(3), x_m=stations)
    assert generator.frequency_indexing == "single"
    assert generator.n_frequencies == round(20.0 * cutoff_hz)
    np.testing.assert_allclose(
        generator.frequencies_hz, np.arange(1, generator.n_frequencies + 1) / 20.0, rtol=1e-15
    )
    for name in ("u", "w"):
        for start in (0, 53, 1234):  # inside the first base period, across it, far beyond it
            fft = generator.component(name, start, 100)  # type: ignore[arg-type]
            direct = generator.direct_sum(name, (start + np.arange(100)) * generator.dt_s)  # type: ignore[arg-type]
            assert np.max(np.abs(fft - direct)) < 2e-12
            assert np.max(np.abs(direct)) > 0.5


def test_single_indexed_first_point_carries_the_band_variance_exactly() -> None:
    """|Y_1l|^2 = 2 P_l for the first sorted point: its period average is exact per seed."""
    generator = SpectralWindGenerator(SMALL_SINGLE, np.random.default_rng(8))
    u = generator.component("u", 0, generator.sample_count)
    target_kw = {
        "mean_speed_mps": 20.0,
        "height_m": 30.0,
        "shear_velocity_mps": generator.shear_velocity_mps,
    }
    edges = generator.cell_edges_hz
    np.testing.assert_allclose(edges[[0, 1, 2, -2, -1]], [0.0, 0.075, 0.125, 1.475, 1.5])
    cells = cell_variances("u", edges, **target_kw)  # type: ignore[arg-type]
    assert np.mean(u[:, 0] ** 2) == pytest.approx(np.sum(cells), rel=1e-12)
    # Up to the quadrature of cell_variances on the first cell [0, 0.075 Hz] (dn = 0.05 Hz).
    assert np.sum(cells) == pytest.approx(band_variance("u", 0.0, 1.5, **target_kw), rel=1e-4)  # type: ignore[arg-type]
    assert abs(np.mean(u[:, -1] ** 2) / np.sum(cells) - 1.0) > 1e-6  # the others scatter


@pytest.mark.parametrize("component", ["u", "w"])
def test_single_indexed_ensemble_covariance_is_the_line_sum(component: str) -> None:
    """Over seeds, E[u_j u_k] = sum_l P_l Gamma_jk(n_l), n_l = l dn, cells centred on n_l."""
    config = SMALL_SINGLE.replace(period_s=120.0)
    generator = SpectralWindGenerator(config, np.random.default_rng(0))
    x = np.asarray(config.stations_m)
    cells = cell_variances(
        component,  # type: ignore[arg-type]
        generator.cell_edges_hz,
        mean_speed_mps=20.0,
        height_m=30.0,
        shear_velocity_mps=generator.shear_velocity_mps,
    )
    expected = np.einsum("fjk,f->jk", _exponential(x, generator.frequencies_hz), cells)
    samples = np.array(
        [
            gust.T @ gust / gust.shape[0]
            for gust in (
                SpectralWindGenerator(config, np.random.default_rng(seed)).component(
                    component,  # type: ignore[arg-type]
                    0,
                    generator.sample_count,
                )
                for seed in range(400)
            )
        ]
    )
    measured = samples.mean(axis=0)
    # Monte-Carlo standard error of the mean over the seeds (zero for the first point).
    error = samples.std(axis=0) / np.sqrt(samples.shape[0]) + 1e-9 * expected[0, 0]
    assert np.max(error) < 0.02 * expected[0, 0]
    assert np.all(np.abs(measured - expected) < 4.5 * error)
    assert expected[0, -1] < 0.7 * expected[0, 0]  # the coherence is visible over 40 m


def test_single_indexed_period_is_the_base_period_and_chunks_join() -> None:
    generator = SpectralWindGenerator(SMALL_SINGLE, np.random.default_rng(5))
    period = generator.sample_count
    assert generator.period_s == pytest.approx(20.0)
    np.testing.assert_allclose(
        generator.component("w", period + 7, 50), generator.component("w", 7, 50), atol=1e-12
    )
    whole = generator.generate(0.0, 30.0)  # 1.5 base periods
    first, second = generator.generate(0.0, 15.0), generator.generate(15.0, 15.0)
    np.testing.assert_allclose(np.vstack([first.u_mps, second.u_mps]), whole.u_mps, atol=1e-12)
    across = generator.generate(18.0, 4.0)  # across the end of the period
    np.testing.assert_allclose(across.u_mps, whole.u_mps[72:88], atol=1e-12)
    np.testing.assert_allclose(across.u_mps[8:], whole.u_mps[:8], atol=1e-12)


def test_default_is_double_indexed_and_both_combs_draw_the_same_phases() -> None:
    rng_double, rng_single = np.random.default_rng(2), np.random.default_rng(2)
    double = SpectralWindGenerator(SMALL, rng_double)
    explicit = SpectralWindGenerator(
        SMALL.replace(frequency_indexing="double"), np.random.default_rng(2)
    )
    single = SpectralWindGenerator(SMALL_SINGLE, rng_single)
    assert double.frequency_indexing == "double"
    assert double.frequencies_hz.shape == (5, 30) and single.frequencies_hz.shape == (30,)
    assert double.period_s == pytest.approx(5 * single.period_s)
    np.testing.assert_array_equal(double.component("u", 0, 80), explicit.component("u", 0, 80))
    # The same draws in the same order (the generators leave the streams at the same place).
    assert rng_double.uniform() == rng_single.uniform()
    assert not np.allclose(double.component("u", 0, 80), single.component("u", 0, 80))
    with pytest.raises(WindInputError, match="not simulated"):
        single.component("v", 0, 10)


@pytest.mark.parametrize("component", ["u", "w"])
def test_field_period_averages_are_the_exact_covariances(component: str) -> None:
    """Over T0 = N_s / dn all lines are orthogonal (Deodatis 1996): averages are exact."""
    config = WindConfig(
        x_end_m=90.0,
        n_points=10,
        period_s=120.0,
        sample_rate_hz=4.0,
        cutoff_hz=1.5,
        frequency_indexing="double",
    )
    generator = SpectralWindGenerator(config, np.random.default_rng(11))
    x = np.asarray(config.stations_m)
    target_kw = {
        "mean_speed_mps": 20.0,
        "height_m": 30.0,
        "shear_velocity_mps": generator.shear_velocity_mps,
    }
    edges = np.arange(generator.n_frequencies + 1) * generator.frequency_step_hz
    cells = cell_variances(component, edges, **target_kw)  # type: ignore[arg-type]
    # Column m of the eq. 10 factor at its own frequencies n_ml, rows scaled to unit norm.
    columns = [
        coherence_cholesky(x, generator.frequencies_hz[m], mean_speed_mps=20.0, decay=7.0)[:, :, m]
        for m in range(x.size)
    ]
    norm = np.sqrt(sum(column**2 for column in columns))
    expected = sum(
        np.einsum("fj,fk,f->jk", column / norm, column / norm, cells) for column in columns
    )
    gust = generator.component(component, 0, x.size * generator.sample_count)  # type: ignore[arg-type]
    np.testing.assert_allclose(gust.T @ gust / gust.shape[0], expected, rtol=1e-9)
    # Every station carries the whole band variance, not only the first.
    variance = band_variance(component, 0.0, 1.5, **target_kw)  # type: ignore[arg-type]
    np.testing.assert_allclose(np.diag(expected), variance, rtol=1e-9)
    # Neighbours 10 m apart: the integral of S Gamma, up to the discretisation in dn.
    neighbour, _ = quad(
        lambda n: float(
            spectrum(component, n, **target_kw)  # type: ignore[arg-type]
            * coherence(n, 10.0, mean_speed_mps=20.0, decay=7.0)
        ),
        0.0,
        1.5,
        limit=200,
    )
    np.testing.assert_allclose(np.diag(expected, 1), neighbour, rtol=0.02)


def test_field_is_periodic_with_n_s_base_periods_and_chunks_join() -> None:
    generator = SpectralWindGenerator(SMALL, np.random.default_rng(5))
    period = generator.n_points * generator.sample_count
    assert generator.period_s == pytest.approx(5 * 20.0)
    np.testing.assert_allclose(
        generator.component("w", period + 7, 50), generator.component("w", 7, 50), atol=1e-10
    )
    assert (
        np.max(
            np.abs(
                generator.component("w", generator.sample_count, 50)
                - generator.component("w", 0, 50)
            )
        )
        > 1e-3
    )
    whole = generator.generate(0.0, 10.0)
    first, second = generator.generate(0.0, 5.0), generator.generate(5.0, 5.0)
    np.testing.assert_allclose(np.vstack([first.u_mps, second.u_mps]), whole.u_mps, atol=1e-12)
    with pytest.raises(WindInputError, match="multiple of dt"):
        generator.generate(0.1, 1.0)


def test_seeded_and_component_independent() -> None:
    one = SpectralWindGenerator(SMALL, np.random.default_rng(9)).generate(0.0, 20.0)
    two = SpectralWindGenerator(SMALL, np.random.default_rng(9)).generate(0.0, 20.0)
    other = SpectralWindGenerator(SMALL, np.random.default_rng(10)).generate(0.0, 20.0)
    np.testing.assert_array_equal(one.u_mps, two.u_mps)
    assert not np.allclose(one.u_mps, other.u_mps)
    assert not np.allclose(one.u_mps / one.u_mps.std(), one.w_mps / one.w_mps.std())
    assert np.all(one.v_mps == 0.0)
    with_v = SpectralWindGenerator(SMALL.replace(along_deck_gust=True), np.random.default_rng(9))
    assert with_v.generate(0.0, 20.0).v_mps.std() > 0.1


def _linear_field() -> SampledWindField:
    t = np.arange(5) * 0.5
    x = np.array([0.0, 10.0, 30.0])
    grid_t, grid_x = np.meshgrid(t, x, indexing="ij")
    return SampledWindField(
        t_s=t,
        x_m=x,
        u_mps=1.0 + 2.0 * grid_t + 0.1 * grid_x,
        v_mps=0.0 * grid_t,
        w_mps=-grid_x,
        mean_speed_mps=20.0,
        direction_sign=-1,
    )


def test_sample_is_bilinear_clamped_in_space_and_strict_in_time() -> None:
    field = _linear_field()
    gust = field.sample(0.75, [5.0, 20.0, 30.0, 45.0, -3.0])
    np.testing.assert_allclose(gust.u, 1.0 + 1.5 + 0.1 * np.array([5.0, 20.0, 30.0, 30.0, 0.0]))
    np.testing.assert_allclose(gust.w, [-5.0, -20.0, -30.0, -30.0, 0.0])
    velocity = field.velocity_map(0.0, [10.0])
    np.testing.assert_allclose(velocity, [[0.0, -(20.0 + 2.0), -10.0]])
    with pytest.raises(WindTimeRangeError, match=r"holds \[0, 2\] s"):
        field.sample(2.6, [0.0])
    with pytest.raises(WindInputError, match="u_mps has shape"):
        SampledWindField(
            t_s=field.t_s,
            x_m=field.x_m,
            u_mps=field.u_mps[:, :2],
            v_mps=field.v_mps,
            w_mps=field.w_mps,
            mean_speed_mps=20.0,
        )


def test_sample_agrees_with_scipy_on_an_uneven_grid_and_keeps_the_shape() -> None:
    """The compiled bilinear kernel (sim_core.kernels.field) against scipy's
    RegularGridInterpolator, on uneven grids, at grid points, ends and inside cells."""
    from scipy.interpolate import RegularGridInterpolator

    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(0.02, 0.08, 40))
    x = np.cumsum(rng.uniform(1.0, 9.0, 15)) - 30.0
    u, v, w = (rng.normal(size=(t.size, x.size)) for _ in range(3))
    field = SampledWindField(t_s=t, x_m=x, u_mps=u, v_mps=v, w_mps=w, mean_speed_mps=20.0)
    times = np.concatenate([t[[0, 5, -1]], rng.uniform(t[0], t[-1], 60)]).reshape(7, 9)
    stations = np.concatenate([x[[0, 3, -1]], rng.uniform(x[0], x[-1], 60)]).reshape(7, 9)
    stations[0, :2] = [x[0] - 40.0, x[-1] + 5.0]  # clamped to the end stations
    gust = field.sample(times, stations)
    assert gust.u.shape == times.shape
    points = np.stack([times.ravel(), np.clip(stations, x[0], x[-1]).ravel()], axis=-1)
    for got, table in ((gust.u, u), (gust.v, v), (gust.w, w)):
        expected = RegularGridInterpolator((t, x), table)(points).reshape(times.shape)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    one = SampledWindField(
        t_s=t[:1], x_m=x, u_mps=u[:1], v_mps=v[:1], w_mps=w[:1], mean_speed_mps=20.0
    )
    np.testing.assert_allclose(one.sample(t[0], x[4]).u, u[0, 4])


def test_sample_grid_is_sample_at_every_time_and_station_bit_for_bit() -> None:
    """The grid form (each interval found once) gives sample's numbers, for the components
    asked for, in their order; times outside the field still raise."""
    rng = np.random.default_rng(9)
    t = np.cumsum(rng.uniform(0.02, 0.08, 40))
    x = np.cumsum(rng.uniform(1.0, 9.0, 15)) - 30.0
    u, v, w = (rng.normal(size=(t.size, x.size)) for _ in range(3))
    field = SampledWindField(t_s=t, x_m=x, u_mps=u, v_mps=v, w_mps=w, mean_speed_mps=20.0)
    times = np.concatenate([t[[0, 7, -1]], rng.uniform(t[0], t[-1], 20)])
    stations = np.concatenate([x[[0, 4]], [x[0] - 3.0, x[-1] + 2.0], rng.uniform(-30, 90, 9)])
    gust = field.sample(times[:, None], stations[None, :])
    grid = field.sample_grid(times, stations, ("w", "u"))
    assert grid.shape == (2, times.size, stations.size)
    assert np.array_equal(grid[0], gust.w) and np.array_equal(grid[1], gust.u)
    with pytest.raises(WindTimeRangeError):
        field.sample_grid(np.array([t[-1] + 1.0]), stations)


def _assert_acceptance(fields: list[SampledWindField], config: WindConfig) -> None:
    """The acceptance statistics over the seeds' fields: u over all of them, w over the first
    8 (variance within 5 %, PSD bands within 20 % from below 0.013 Hz to above 1.5 Hz,
    coherence within 0.1)."""
    u_check = check_field(fields, config, "u")
    assert abs(u_check.variance_error) < 0.05
    assert np.max(np.abs(u_check.psd_errors)) < 0.20
    assert u_check.band_centres_hz[0] < 0.013 and u_check.band_centres_hz[-1] > 1.5
    assert np.max(np.abs(u_check.coherence_errors)) < 0.1
    w_check = check_field(fields[:8], config, "w")
    assert abs(w_check.variance_error) < 0.05
    assert np.max(np.abs(w_check.psd_errors)) < 0.20
    assert np.max(np.abs(w_check.coherence_errors)) < 0.1


@pytest.mark.slow
def test_acceptance_variance_psd_coherence() -> None:
    """600 s at 20 Hz on 50 points; statistics averaged over seeds (and station pairs)."""
    fields = []
    for seed in range(16):
        generator = SpectralWindGenerator(ACCEPTANCE, np.random.default_rng(seed))
        u = generator.component("u", 0, 12000)
        w = generator.component("w", 0, 12000) if seed < 8 else np.zeros_like(u)
        fields.append(
            SampledWindField(
                t_s=np.arange(12000) * 0.05,
                x_m=generator.x_m,
                u_mps=u,
                v_mps=np.zeros_like(u),
                w_mps=w,
                mean_speed_mps=20.0,
            )
        )
    _assert_acceptance(fields, ACCEPTANCE)


@pytest.mark.slow
def test_acceptance_variance_psd_coherence_single_indexed() -> None:
    """The acceptance case with the single-indexed comb: the same ensemble statistics."""
    fields = []
    for seed in range(16):
        generator = SpectralWindGenerator(ACCEPTANCE_SINGLE, np.random.default_rng(seed))
        fields.append(generator.generate(0.0, 600.0))
    _assert_acceptance(fields, ACCEPTANCE_SINGLE)
