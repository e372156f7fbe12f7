"""A Welch peak-picker over each crossing of the deck (the example plug-in's method).

The IMU channel's specific force (body y for "lateral", body z for "vertical", m/s^2) is
kept while the car is on the deck: an IMU sample's station is the odometry's, interpolated
linearly at its stamp, and only once the odometry has passed that stamp; the deck is
``[bridge_start_m, bridge_end_m]`` from the context. When the car leaves the deck, the
crossing's record is put on a uniform grid at its median sample rate (np.interp: the
field IMU's stamps jitter and have gaps), its mean removed, and its PSD estimated by
Welch's method (scipy.signal.welch: Hann windows of ``segment_s``, half overlap; Welch
1967). With ``combine_passes`` the PSDs of every crossing so far are averaged (weighted by
their windows); the ``peak_count`` largest local maxima in the band are refined by a parabola
through the log PSD at the peak bin and its neighbours, and a peak is *confirmed* when it
stands ``confirm_snr_db`` over the median PSD of the band. The car's own resonances are not
removed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import find_peaks, welch

from sim_core.identify.plugin import (
    EstimatorContext,
    PluginEstimate,
    PluginPeak,
    SensorBlock,
)

#: Default settings; the band defaults to the channel's.
DEFAULTS: dict[str, Any] = {
    "segment_s": 12.0,
    "band_low_hz": None,
    "band_high_hz": None,
    "peak_count": 4,
    "confirm_snr_db": 10.0,
    "combine_passes": True,
}
BANDS_HZ = {"lateral": (0.3, 2.0), "vertical": (0.2, 0.65)}
AXIS = {"lateral": 1, "vertical": 2}


class WelchPeakPicker:
    """Welch PSD of the IMU channel over each crossing, its largest peaks (scipy)."""

    channels = ("lateral", "vertical")

    def __init__(self, context: EstimatorContext, settings: Mapping[str, Any]) -> None:
        unknown = sorted(set(settings) - set(DEFAULTS))
        if unknown:
            raise ValueError(f"unknown setting(s) {unknown}; known: {sorted(DEFAULTS)}")
        s = {**DEFAULTS, **settings}
        low, high = BANDS_HZ[context.channel]
        self.band_hz = (
            float(low if s["band_low_hz"] is None else s["band_low_hz"]),
            float(high if s["band_high_hz"] is None else s["band_high_hz"]),
        )
        self.segment_s = float(s["segment_s"])
        self.peak_count = int(s["peak_count"])
        self.confirm_snr_db = float(s["confirm_snr_db"])
        self.combine_passes = bool(s["combine_passes"])
        if not (0.0 <= self.band_hz[0] < self.band_hz[1]) or self.segment_s <= 0.0:
            raise ValueError(f"band {self.band_hz} Hz or segment_s {self.segment_s} s invalid")
        if self.peak_count < 1:
            raise ValueError(f"peak_count = {self.peak_count} must be >= 1")
        self.axis = AXIS[context.channel]
        self.deck_m = (context.bridge_start_m, context.bridge_end_m)
        self._imu_t: list[NDArray[np.int64]] = []
        self._imu_v: list[NDArray[np.float64]] = []
        self._odom_t = np.zeros(0, dtype=np.int64)
        self._odom_x = np.zeros(0)
        self._crossing_t: list[int] = []
        self._crossing_v: list[float] = []
        self._on_deck = False
        self._passes = 0
        #: each completed crossing's (frequency grid, PSD, windows)
        self._psds: list[tuple[NDArray[np.float64], NDArray[np.float64], int]] = []

    def feed(self, block: SensorBlock) -> Sequence[PluginEstimate]:
        """Keep the block's samples; the final estimates of the crossings it completed."""
        if block.imu.t_ns.size:
            self._imu_t.append(block.imu.t_ns)
            self._imu_v.append(block.imu.specific_force_mps2[:, self.axis])
        if block.odometry.t_ns.size:
            self._odom_t = np.concatenate([self._odom_t[-1:], block.odometry.t_ns])
            self._odom_x = np.concatenate([self._odom_x[-1:], block.odometry.x_m])
        if not self._imu_t or self._odom_t.size < 2:
            return []
        t = np.concatenate(self._imu_t)
        v = np.concatenate(self._imu_v)
        ready = t <= self._odom_t[-1]  # placed only once the odometry has passed them
        placeable = ready & (t >= self._odom_t[0])
        x = np.interp(t[placeable], self._odom_t, self._odom_x)
        self._imu_t, self._imu_v = [t[~ready]], [v[~ready]]
        out: list[PluginEstimate] = []
        for stamp, value, station in zip(t[placeable], v[placeable], x, strict=True):
            on = self.deck_m[0] <= station <= self.deck_m[1]
            if on:
                self._crossing_t.append(int(stamp))
                self._crossing_v.append(float(value))
            elif self._on_deck:
                estimate = self._end_crossing()
                if estimate is not None:
                    out.append(estimate)
            self._on_deck = on
        return out

    def _end_crossing(self) -> PluginEstimate | None:
        t = np.asarray(self._crossing_t, dtype=np.int64)
        v = np.asarray(self._crossing_v, dtype=np.float64)
        self._crossing_t, self._crossing_v = [], []
        index = self._passes
        self._passes += 1
        if t.size < 16:
            return None
        rate_hz = 1e9 / float(np.median(np.diff(t)))
        grid = np.arange(t[0], t[-1], 1e9 / rate_hz)
        y = np.interp(grid, t, v)
        y -= y.mean()
        nperseg = min(y.size, round(self.segment_s * rate_hz))
        f, psd = welch(y, fs=rate_hz, window="hann", nperseg=nperseg, noverlap=nperseg // 2)
        windows = max(1, 1 + (y.size - nperseg) // (nperseg - nperseg // 2))
        if self.combine_passes:
            self._psds.append((f, psd, windows))
            # crossings of other lengths may have had shorter windows: other grids
            used = [p for p in self._psds if p[0].shape == f.shape and np.allclose(p[0], f)]
        else:
            used = [(f, psd, windows)]
        total = sum(w for _, _, w in used)
        mean = sum(p * w for _, p, w in used) / total
        return PluginEstimate(
            stamp_ns=int(t[-1]),
            peaks=tuple(self._peaks(f, mean)),
            final=True,
            pass_index=index,
            window_start_ns=int(t[0]),
            window_length_s=nperseg / rate_hz,
            windows_combined=int(total),
            passes_combined=len(used),
            spectrum_frequency_hz=f,
            spectrum_amplitude=np.sqrt(mean),
            sample_rate_hz=rate_hz,
            method="example-welch-peak-picker",
        )

    def _peaks(self, f: NDArray[np.float64], psd: NDArray[np.float64]) -> list[PluginPeak]:
        band = (f >= self.band_hz[0]) & (f <= self.band_hz[1]) & (psd > 0.0)
        if np.count_nonzero(band) < 3:
            return []
        floor = float(np.median(psd[band]))
        candidates, _ = find_peaks(np.where(band, psd, 0.0))
        candidates = candidates[band[candidates]]
        best = candidates[np.argsort(psd[candidates])[::-1][: self.peak_count]]
        peaks = []
        for k in best:
            lo, mid, hi = np.log(psd[k - 1 : k + 2])
            curvature = lo - 2.0 * mid + hi
            shift = 0.5 * (lo - hi) / curvature if curvature < 0.0 else 0.0
            frequency = float(f[k] + shift * (f[1] - f[0]))
            snr_db = 10.0 * math.log10(psd[k] / floor)
            peaks.append(
                PluginPeak(
                    frequency_hz=frequency,
                    confirmed=snr_db >= self.confirm_snr_db,
                    confidence=float(np.clip(snr_db / (2.0 * self.confirm_snr_db), 0.0, 1.0)),
                    amplitude=float(math.sqrt(psd[k])),
                    snr_db=snr_db,
                )
            )
        return sorted(peaks, key=lambda p: p.frequency_hz)
