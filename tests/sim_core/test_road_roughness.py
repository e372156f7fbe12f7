"""ISO 8608 road profiles: class level and slope, two coherent tracks, tyre patch, seeding."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from sim_core.errors import ConfigError
from sim_core.road import ISO_CLASSES, N0_CPM, RoadConfig, RoadError, RoadProfile
from sim_core.road import for_preset as road_for_preset
from sim_core.road.roughness import track_cross_spectrum_ratio

LENGTH_M = 2000.0


def _profile(config: RoadConfig, seed: int = 1, width_m: float = 1.5) -> RoadProfile:
    return RoadProfile.generate(
        config,
        x_min_m=0.0,
        x_max_m=LENGTH_M,
        track_width_m=width_m,
        rng=np.random.default_rng(seed),
    )


def _psd(profile: RoadProfile, track: int) -> tuple[np.ndarray, np.ndarray]:
    step = profile.x_m[1] - profile.x_m[0]
    return signal.welch(profile.elevation_m[track], fs=1.0 / step, nperseg=4096)


def test_class_levels_follow_iso_8608() -> None:
    # Geometric means of the class limits, x4 per class: A 16e-6 m^3, B 64e-6, ...
    assert RoadConfig().roughness_class == "A"
    for k, name in enumerate(ISO_CLASSES):
        assert RoadConfig(roughness_class=name).gd_n0_m3 == pytest.approx(16e-6 * 4**k)


@pytest.mark.parametrize("name", ["A", "C"])
def test_psd_level_and_waviness(name: str) -> None:
    """Welch PSD in 0.05-1 cycles/m (below the tyre filter's reach): Gd(n0) within the class
    limits, 2^(2k+3) to 2^(2k+5) x 1e-6 m^3, and the slope -w = -2."""
    config = RoadConfig(roughness_class=name, tyre_patch_length_m=0.0)
    levels, slopes = [], []
    for seed in range(4):
        n, gd = _psd(_profile(config, seed), 0)
        band = (n >= 0.05) & (n <= 1.0)
        fit = np.polyfit(np.log(n[band] / N0_CPM), np.log(gd[band]), 1)
        slopes.append(fit[0])
        levels.append(np.exp(fit[1]))
    k = ISO_CLASSES.index(name)
    assert 2.0 ** (2 * k + 3) * 1e-6 < np.mean(levels) < 2.0 ** (2 * k + 5) * 1e-6
    assert np.mean(levels) == pytest.approx(config.gd_n0_m3, rel=0.15)
    assert np.mean(slopes) == pytest.approx(-2.0, abs=0.1)


def test_tracks_share_the_psd_and_the_isotropic_coherence() -> None:
    width = 1.5
    config = RoadConfig(tyre_patch_length_m=0.0)
    coherence, psd_ratio = [], []
    for seed in range(4):
        profile = _profile(config, seed, width)
        step = profile.x_m[1] - profile.x_m[0]
        n, cross = signal.csd(
            profile.elevation_m[0], profile.elevation_m[1], fs=1.0 / step, nperseg=2048
        )
        _, left = _psd(profile, 0)
        _, right = _psd(profile, 1)
        _, left_c = signal.welch(profile.elevation_m[0], fs=1.0 / step, nperseg=2048)
        _, right_c = signal.welch(profile.elevation_m[1], fs=1.0 / step, nperseg=2048)
        coherence.append(np.real(cross) / np.sqrt(left_c * right_c))
        psd_ratio.append(right[1:200] / left[1:200])
    measured = np.mean(coherence, axis=0)
    for target_n in (0.1, 0.3, 1.0):
        i = int(np.argmin(np.abs(n - target_n)))
        expected = float(track_cross_spectrum_ratio(n[i], width))
        assert measured[i] == pytest.approx(expected, abs=0.12), target_n
    assert np.median(np.mean(psd_ratio, axis=0)) == pytest.approx(1.0, abs=0.1)
    assert track_cross_spectrum_ratio(0.0, width) == 1.0
    identical = _profile(RoadConfig(track_model="identical"))
    assert np.array_equal(identical.elevation_m[0], identical.elevation_m[1])


def test_tyre_patch_is_a_moving_average_filter() -> None:
    sharp = _profile(RoadConfig(roughness_class="C", tyre_patch_length_m=0.0))
    patch = _profile(RoadConfig(roughness_class="C", tyre_patch_length_m=0.2))
    n, raw = _psd(sharp, 0)
    _, filtered = _psd(patch, 0)
    for target in (0.5, 1.5, 2.5):
        i = int(np.argmin(np.abs(n - target)))
        assert filtered[i] / raw[i] == pytest.approx(np.sinc(n[i] * 0.2) ** 2, rel=0.02)


def test_same_seed_same_profile_and_sampling() -> None:
    a = _profile(RoadConfig(), 5)
    b = _profile(RoadConfig(), 5)
    assert np.array_equal(a.elevation_m, b.elevation_m)
    assert not np.array_equal(a.elevation_m, _profile(RoadConfig(), 6).elevation_m)
    x = np.array([10.0, 10.025, 10.05])
    h, slope = a.sample(x, np.array([0, 0, 0]))
    assert h[1] == pytest.approx(0.5 * (h[0] + h[2]))
    assert h[0] == pytest.approx(a.elevation_m[0, 200]) and slope.shape == (3,)
    with pytest.raises(RoadError, match="outside its extent"):
        a.sample(np.array([LENGTH_M + 1.0]), np.array([0]))


def test_sample_is_numpy_interp_on_each_track_and_keeps_the_shape() -> None:
    """The compiled lookup (sim_core.kernels.road) against numpy.interp of each track's
    table, at grid points, ends and inside cells, for points of any shape."""
    a = _profile(RoadConfig(), 3)
    rng = np.random.default_rng(2)
    x = np.concatenate([a.x_m[[0, 1, 57, -1]], rng.uniform(a.x_m[0], a.x_m[-1], 44)])
    x = x.reshape(4, 3, 4)
    side = rng.integers(0, 2, x.shape)
    h, slope = a.sample(x, side)
    assert h.shape == slope.shape == x.shape
    for track in (0, 1):
        mine = side == track
        expected_h = np.interp(x[mine], a.x_m, a.elevation_m[track])
        expected_slope = np.interp(x[mine], a.x_m, a.slope[track])
        np.testing.assert_allclose(h[mine], expected_h, rtol=0, atol=1e-15)
        np.testing.assert_allclose(slope[mine], expected_slope, rtol=0, atol=1e-13)
    h_one, _ = a.sample(x[0, 0, 0], side[0, 0, 0])
    assert h_one.shape == () and h_one == h[0, 0, 0]


def test_smooth_and_presets_and_config_errors() -> None:
    smooth = _profile(RoadConfig(enabled=False))
    h, slope = smooth.sample(np.array([3.0]), np.array([1]))
    assert h[0] == 0.0 and slope[0] == 0.0
    assert road_for_preset("kph").enabled and not road_for_preset("yang2004").enabled
    with pytest.raises(ConfigError, match="n_min_cpm"):
        RoadConfig(n_min_cpm=3.0, n_max_cpm=2.0)
    with pytest.raises(ConfigError, match="sample_step_m"):
        RoadConfig(sample_step_m=0.4)
    with pytest.raises(RoadError, match="empty"):
        RoadProfile.generate(
            RoadConfig(), x_min_m=1.0, x_max_m=1.0, track_width_m=1.5, rng=np.random.default_rng(1)
        )
