"""Welch-averaged power spectra over windows, on-bridge segments and passes.

One crossing of the KPH deck at 72 km/h gives about 25 s of record: a single spectrum of it
scatters by a few percent in frequency on a lightly damped random response, whatever the
peak interpolation (PEERS.md). Averaging the power of several windows (Welch 1967) does not
sharpen a peak but steadies its shape and the noise floor around it, and averaging passes
(crossings) adds independent records. This module averages, on **one common frequency
grid**, the periodograms of every window of every on-bridge segment of every pass.

Equations (Welch 1967, IEEE Trans. Audio Electroacoust. 15(2); Heinzel, Rüdiger & Schilling
2002, "Spectrum and spectral density estimation by the DFT", MPI Gravitational Physics,
sections 9-10). A window of ``N = round(window_s * fs)`` samples ``x_n`` (detrended, then
multiplied by the taper ``w_n``) is transformed with ``nfft`` points (the next power of two
>= ``pad_factor * N``, zero padded), and its one-sided power spectral density is

    P(f_k) = 2 |X(f_k)|^2 / (fs * S2),     S2 = sum_n w_n^2,

(not doubled at 0 Hz and at Nyquist), in (signal unit)^2/Hz: its sum times ``fs / nfft`` is
the variance of the windowed record. Windows start every ``(1 - overlap_fraction) * N``
samples inside a segment; the last window ends at or before the segment's end. The average
is the plain mean over all windows, each window weighing the same, whichever segment or pass
it comes from (Welch's estimate; a pass with more windows counts more).

Segments shorter than a window (``short_segment``): ``"pad"`` (default) uses a segment of at
least ``min_segment_s`` whole, as one window of its own length tapered by its own window and
zero padded to ``nfft``; its density is scaled by its own ``S2`` so it estimates the same
PSD, only with a coarser resolution ``fs / n``. ``"skip"`` drops it. Segments shorter than
``min_segment_s`` (default 4 s: below that the resolution ``1/T`` of 0.25 Hz no longer
separates KPH's L1 from L2, 0.68 and 1.15 Hz) are always dropped.

A peak of the averaged PSD is found with :func:`~sim_core.identify.spectrum.find_peaks_in_band`
on the equivalent amplitude spectrum ``A(f) = sqrt(2 P(f) ENBW)``, ``ENBW = fs S2 / S1^2``
(``S1 = sum_n w_n``): a stationary sine of amplitude ``a`` reads ``a`` at its bin (the same
scaling as :func:`~sim_core.identify.spectrum.amplitude_spectrum`), and the log-parabolic
refinement of ``A`` is that of ``P`` (the logarithm only halves). Each window's own peaks
are kept (``window_peak_frequency_hz``) for a scatter plot and for the stability measure of
:mod:`sim_core.identify.confidence`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sim_core.config import ConfigBase, param
from sim_core.errors import ConfigError
from sim_core.identify.errors import IdentifyError, SpectrumInputError
from sim_core.identify.spectrum import WINDOWS, Peak, Spectrum, find_peaks_in_band

SHORT_SEGMENT_POLICIES = ("pad", "skip")


@dataclass(frozen=True, kw_only=True)
class AveragingConfig(ConfigBase):
    """Window, overlap and padding of the averaged spectrum, and the peak search band."""

    window_s: float = param(12.0, unit="s", doc="window length of one periodogram", gt=0.0)
    overlap_fraction: float = param(
        0.5, doc="overlap of successive windows in a segment", ge=0.0, lt=1.0
    )
    pad_factor: int = param(8, doc="FFT length >= pad_factor x window samples", ge=1, le=64)
    window: str = param("hann", doc="taper of each window", choices=WINDOWS)
    short_segment: str = param(
        "pad",
        doc="a segment shorter than a window: used whole (pad) or dropped (skip)",
        choices=SHORT_SEGMENT_POLICIES,
    )
    min_segment_s: float = param(
        4.0, unit="s", doc="segments shorter than this are always dropped", ge=0.0
    )
    detrend: bool = param(True, doc="remove mean and linear trend of each window")
    band_low_hz: float = param(0.3, unit="Hz", doc="lower edge of the peak search band", ge=0.0)
    band_high_hz: float = param(2.0, unit="Hz", doc="upper edge of the peak search band", gt=0.0)
    peak_count: int = param(2, doc="peaks kept per window and on the average", ge=1, le=16)

    def check(self) -> None:
        if self.band_high_hz <= self.band_low_hz:
            raise ConfigError(
                f"band_high_hz = {self.band_high_hz} must exceed band_low_hz = {self.band_low_hz}"
            )

    @property
    def band_hz(self) -> tuple[float, float]:
        """The peak search band (low, high) in Hz."""
        return (self.band_low_hz, self.band_high_hz)


@dataclass(frozen=True)
class AveragedSpectrum:
    """A Welch-averaged one-sided PSD and the windows that made it.

    Attributes:
        frequency_hz: bin frequencies (n_bins,) Hz, ``k fs / nfft``.
        psd: averaged one-sided power spectral density (n_bins,), (signal unit)^2/Hz.
        sample_rate_hz: common sampling rate of all segments, Hz.
        window_samples: samples in a full window, N.
        nfft: FFT length (common grid).
        enbw_hz: equivalent noise bandwidth of a full window, ``fs S2 / S1^2``, Hz.
        resolution_hz: ``fs / N``, the resolution of a full window, Hz.
        band_hz: the peak search band (low, high), Hz.
        n_windows: windows averaged.
        n_segments: segments that gave at least one window.
        n_passes: passes that gave at least one window.
        window_pass_index, window_segment_index: (n_windows,) which pass and which segment
            (counted within its pass) each window comes from.
        window_start_s: (n_windows,) start time of each window, s (from the segment's start
            time if given, else from the segment's first sample).
        window_samples_used: (n_windows,) samples in each window (N, or fewer for a padded
            short segment).
        window_peak_frequency_hz, window_peak_amplitude: (n_windows, peak_count) the peaks of
            each window's own amplitude spectrum in the band, sorted by frequency; NaN where
            a window has fewer peaks.
    """

    frequency_hz: NDArray[np.float64]
    psd: NDArray[np.float64]
    sample_rate_hz: float
    window_samples: int
    nfft: int
    enbw_hz: float
    resolution_hz: float
    band_hz: tuple[float, float]
    n_windows: int
    n_segments: int
    n_passes: int
    window_pass_index: NDArray[np.intp]
    window_segment_index: NDArray[np.intp]
    window_start_s: NDArray[np.float64]
    window_samples_used: NDArray[np.intp]
    window_peak_frequency_hz: NDArray[np.float64]
    window_peak_amplitude: NDArray[np.float64]

    def amplitude_spectrum(self) -> Spectrum:
        """The equivalent amplitude spectrum ``sqrt(2 P ENBW)`` (a sine of amplitude a reads
        a), with the full window's resolution, for :func:`find_peaks_in_band`."""
        amplitude = np.sqrt(2.0 * np.maximum(self.psd, 0.0) * self.enbw_hz)
        return Spectrum(self.frequency_hz, amplitude, self.resolution_hz)

    def peaks(
        self, band_hz: tuple[float, float] | None = None, *, count: int | None = None
    ) -> list[Peak]:
        """The ``count`` largest refined peaks of the averaged spectrum in the band (default:
        the configured band and peak count), sorted by frequency; amplitudes as in
        :meth:`amplitude_spectrum`.

        Raises:
            IdentifyError: no local maximum in the band.
        """
        band = self.band_hz if band_hz is None else band_hz
        wanted = self.window_peak_frequency_hz.shape[1] if count is None else count
        return find_peaks_in_band(self.amplitude_spectrum(), band, count=max(wanted, 1))

    def band_mask(self, band_hz: tuple[float, float] | None = None) -> NDArray[np.bool_]:
        """Bins inside the band (default: the configured band)."""
        low, high = self.band_hz if band_hz is None else band_hz
        return (self.frequency_hz >= low) & (self.frequency_hz <= high)


def on_bridge_segments(
    signal: ArrayLike, on_bridge: ArrayLike, *, min_samples: int = 1
) -> list[NDArray[np.float64]]:
    """The contiguous runs of ``signal`` where ``on_bridge`` is true, in order.

    Args:
        signal: samples (K,).
        on_bridge: flags (K,).
        min_samples: runs shorter than this are dropped.
    """
    x = np.asarray(signal, dtype=np.float64)
    mask = np.asarray(on_bridge, dtype=bool)
    if x.shape != mask.shape or x.ndim != 1:
        raise SpectrumInputError(
            f"signal {x.shape} and on_bridge {mask.shape} must be 1-D of equal length"
        )
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)
    return [x[a:b].copy() for a, b in zip(starts, stops, strict=True) if b - a >= min_samples]


def _taper(name: str, n: int) -> NDArray[np.float64]:
    if name == "hann":
        return np.asarray(np.hanning(n), dtype=np.float64)
    if name == "hamming":
        return np.asarray(np.hamming(n), dtype=np.float64)
    return np.ones(n)


def _detrend_rows(frames: NDArray[np.float64]) -> NDArray[np.float64]:
    n = frames.shape[-1]
    ramp = np.arange(n, dtype=np.float64) - 0.5 * (n - 1)
    mean = frames.mean(axis=-1, keepdims=True)
    slope = (frames @ ramp)[..., None] / float(ramp @ ramp)
    return frames - mean - slope * ramp


def average_psd(
    passes: Sequence[Sequence[ArrayLike]],
    sample_rate_hz: float,
    config: AveragingConfig | None = None,
    *,
    segment_start_s: Sequence[Sequence[float]] | None = None,
    gates: Sequence[Sequence[ArrayLike | None]] | None = None,
) -> AveragedSpectrum:
    """Welch-average the PSD of every window of every segment of every pass.

    Args:
        passes: one entry per pass (crossing), each a sequence of segments (1-D arrays of
            one channel, e.g. from :func:`on_bridge_segments`). All at ``sample_rate_hz``.
        sample_rate_hz: common sampling rate, Hz (> 0).
        config: window, overlap, padding and band; default :class:`AveragingConfig()`.
        segment_start_s: optional start time of each segment (same nesting as ``passes``),
            only used for ``window_start_s``.
        gates: optional weights in [0, 1] of each segment's samples (same nesting; None for
            a segment without one): the IMU's gaps gated out
            (:func:`~sim_core.identify.gating.gap_gate`). Each window is then detrended by
            a line fitted with the gate's weights, multiplied by the gate and the taper, and
            its density scaled by its own ``sum (w g)^2``; a window with less than
            :data:`MIN_GATED_POWER` of the taper's ``sum w^2`` left is dropped.

    Returns:
        The averaged spectrum on the common grid ``k fs / nfft``.

    Raises:
        IdentifyError: no segment is long enough to give a window.
        SpectrumInputError: a bad argument (non-finite samples, a 2-D segment, ...).
    """
    cfg = AveragingConfig() if config is None else config
    if not sample_rate_hz > 0.0:
        raise SpectrumInputError(f"sample_rate_hz = {sample_rate_hz!r} must be > 0")
    fs = float(sample_rate_hz)
    n_win = round(cfg.window_s * fs)
    if n_win < 8:
        raise SpectrumInputError(
            f"window_s = {cfg.window_s} s at {fs:g} Hz gives {n_win} samples (< 8)"
        )
    n_min = max(round(cfg.min_segment_s * fs), 8)
    hop = max(round((1.0 - cfg.overlap_fraction) * n_win), 1)
    nfft = 1 << int(np.ceil(np.log2(cfg.pad_factor * n_win)))
    freq = np.asarray(np.fft.rfftfreq(nfft, d=1.0 / fs), dtype=np.float64)
    one_sided = np.full(freq.size, 2.0)
    one_sided[0] = 1.0
    if nfft % 2 == 0:
        one_sided[-1] = 1.0
    w_full = _taper(cfg.window, n_win)
    s1_full = float(np.sum(w_full))
    s2_full = float(np.sum(w_full**2))
    enbw = fs * s2_full / s1_full**2
    band = cfg.band_hz

    psd_sum = np.zeros(freq.size)
    pass_idx: list[int] = []
    seg_idx: list[int] = []
    starts_s: list[float] = []
    used: list[int] = []
    peak_f: list[NDArray[np.float64]] = []
    peak_a: list[NDArray[np.float64]] = []
    segments_used = 0
    passes_used: set[int] = set()
    for p, segments in enumerate(passes):
        for s, segment in enumerate(segments):
            x = np.asarray(segment, dtype=np.float64)
            if x.ndim != 1:
                raise SpectrumInputError(f"pass {p} segment {s} must be 1-D, got {x.shape}")
            if not np.all(np.isfinite(x)):
                raise SpectrumInputError(f"pass {p} segment {s} holds non-finite samples")
            if x.size < n_min:
                continue
            gate = None if gates is None or gates[p][s] is None else np.asarray(gates[p][s])
            if gate is not None and gate.shape != x.shape:
                raise SpectrumInputError(
                    f"pass {p} segment {s}: gate {gate.shape} for samples {x.shape}"
                )
            if gate is not None and np.all(gate == 1.0):
                gate = None
            if gate is not None:
                gated = _gated_windows(x, gate, n_win, hop, cfg, fs, nfft, one_sided, s2_full)
                if gated is None:
                    continue
                offsets, power_density, amplitude, lengths = gated
                psd_sum += power_density.sum(axis=0)
                t0 = 0.0 if segment_start_s is None else float(segment_start_s[p][s])
                for j, offset in enumerate(offsets):
                    f_j, a_j = _window_peaks(
                        Spectrum(freq, amplitude[j], fs / lengths), band, cfg.peak_count
                    )
                    peak_f.append(f_j)
                    peak_a.append(a_j)
                    pass_idx.append(p)
                    seg_idx.append(s)
                    starts_s.append(t0 + float(offset) / fs)
                    used.append(int(lengths))
                segments_used += 1
                passes_used.add(p)
                continue
            if x.size >= n_win:
                offsets = np.arange(0, x.size - n_win + 1, hop)
                frames = np.lib.stride_tricks.sliding_window_view(x, n_win)[offsets]
                w = w_full
                s1, s2 = s1_full, s2_full
            elif cfg.short_segment == "pad":
                offsets = np.array([0])
                frames = x[None, :]
                w = _taper(cfg.window, x.size)
                s1, s2 = float(np.sum(w)), float(np.sum(w**2))
            else:
                continue
            frames = _detrend_rows(frames) if cfg.detrend else frames
            spectra = np.fft.rfft(frames * w, n=nfft, axis=-1)
            power = np.abs(spectra) ** 2
            psd_sum += (one_sided / (fs * s2)) * power.sum(axis=0)
            amplitude = np.abs(spectra) * (2.0 / s1)
            resolution = fs / frames.shape[1]
            t0 = 0.0 if segment_start_s is None else float(segment_start_s[p][s])
            for j, offset in enumerate(offsets):
                f_j, a_j = _window_peaks(
                    Spectrum(freq, amplitude[j], resolution), band, cfg.peak_count
                )
                peak_f.append(f_j)
                peak_a.append(a_j)
                pass_idx.append(p)
                seg_idx.append(s)
                starts_s.append(t0 + float(offset) / fs)
                used.append(int(frames.shape[1]))
            segments_used += 1
            passes_used.add(p)
    n_windows = len(pass_idx)
    if n_windows == 0:
        raise IdentifyError(
            f"no segment reaches {cfg.min_segment_s:g} s"
            + (
                f" (or the {cfg.window_s:g} s window: short segments skipped)"
                if cfg.short_segment == "skip"
                else ""
            )
        )
    return AveragedSpectrum(
        frequency_hz=freq,
        psd=psd_sum / n_windows,
        sample_rate_hz=fs,
        window_samples=n_win,
        nfft=nfft,
        enbw_hz=enbw,
        resolution_hz=fs / n_win,
        band_hz=band,
        n_windows=n_windows,
        n_segments=segments_used,
        n_passes=len(passes_used),
        window_pass_index=np.asarray(pass_idx, dtype=np.intp),
        window_segment_index=np.asarray(seg_idx, dtype=np.intp),
        window_start_s=np.asarray(starts_s, dtype=np.float64),
        window_samples_used=np.asarray(used, dtype=np.intp),
        window_peak_frequency_hz=np.vstack(peak_f),
        window_peak_amplitude=np.vstack(peak_a),
    )


#: A gated window keeps at least this share of its taper's ``sum w^2`` (else it is dropped:
#: mostly gap, its periodogram would rest on few samples).
MIN_GATED_POWER = 0.5


def _gated_windows(
    x: NDArray[np.float64],
    gate: NDArray[np.float64],
    n_win: int,
    hop: int,
    cfg: AveragingConfig,
    fs: float,
    nfft: int,
    one_sided: NDArray[np.float64],
    s2_full: float,
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64], int] | None:
    """The windows of one gated segment (see :func:`average_psd`'s ``gates``): their
    offsets, densities (rows, bins), amplitude spectra (rows, bins) and length; None when
    no window keeps :data:`MIN_GATED_POWER`."""
    g = np.clip(np.asarray(gate, dtype=np.float64), 0.0, 1.0)
    if x.size >= n_win:
        offsets = np.arange(0, x.size - n_win + 1, hop)
        frames = np.lib.stride_tricks.sliding_window_view(x, n_win)[offsets]
        weights = np.lib.stride_tricks.sliding_window_view(g, n_win)[offsets]
        w = _taper(cfg.window, n_win)
        reference = s2_full
    elif cfg.short_segment == "pad":
        offsets = np.array([0])
        frames, weights = x[None, :], g[None, :]
        w = _taper(cfg.window, x.size)
        reference = float(np.sum(w**2))
    else:
        return None
    n = frames.shape[1]
    if cfg.detrend:  # the line of each window fitted with the gate's weights
        ramp = np.arange(n, dtype=np.float64) - 0.5 * (n - 1)
        s0 = weights.sum(axis=1)
        s_1 = weights @ ramp
        s_2 = weights @ ramp**2
        b0 = (weights * frames).sum(axis=1)
        b1 = (weights * frames) @ ramp
        det = s0 * s_2 - s_1**2
        safe = np.where(det > 0.0, det, 1.0)
        intercept = np.where(det > 0.0, (s_2 * b0 - s_1 * b1) / safe, 0.0)
        slope = np.where(det > 0.0, (s0 * b1 - s_1 * b0) / safe, 0.0)
        frames = frames - intercept[:, None] - slope[:, None] * ramp
    tapers = weights * w
    s1 = tapers.sum(axis=1)
    s2 = (tapers**2).sum(axis=1)
    keep = s2 >= MIN_GATED_POWER * reference
    if not np.any(keep):
        return None
    spectra = np.fft.rfft(frames[keep] * tapers[keep], n=nfft, axis=-1)
    power = np.abs(spectra) ** 2
    density = one_sided * power / (fs * s2[keep][:, None])
    amplitude = np.abs(spectra) * (2.0 / s1[keep][:, None])
    return offsets[keep], density, amplitude, n


def _window_peaks(
    spectrum: Spectrum, band: tuple[float, float], count: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    f = np.full(count, np.nan)
    a = np.full(count, np.nan)
    try:
        found = find_peaks_in_band(spectrum, band, count=count)
    except IdentifyError:
        found = []
    for i, peak in enumerate(found):
        f[i] = peak.frequency_hz
        a[i] = peak.amplitude
    return f, a


def combine(first: AveragedSpectrum, *others: AveragedSpectrum) -> AveragedSpectrum:
    """Pool averaged spectra made on the same grid (e.g. one per pass, as passes come in).

    The pooled PSD is the window-count weighted mean ``sum_i n_i P_i / sum_i n_i``, exactly
    what :func:`average_psd` gives on all the windows at once. Pass indices of each later
    spectrum are shifted past those of the earlier ones, so passes stay distinct.

    Raises:
        SpectrumInputError: the grids (rate, window, nfft, band or peak count) differ.
    """
    parts = (first, *others)
    for other in others:
        same = (
            other.sample_rate_hz == first.sample_rate_hz
            and other.window_samples == first.window_samples
            and other.nfft == first.nfft
            and other.band_hz == first.band_hz
            and other.window_peak_frequency_hz.shape[1] == first.window_peak_frequency_hz.shape[1]
            and other.enbw_hz == first.enbw_hz
        )
        if not same:
            raise SpectrumInputError("averaged spectra on different grids cannot be combined")
    n = np.array([p.n_windows for p in parts], dtype=np.float64)
    psd = np.sum([p.psd * k for p, k in zip(parts, n, strict=True)], axis=0) / n.sum()
    shifted: list[NDArray[np.intp]] = []
    base = 0
    for p in parts:
        shifted.append(p.window_pass_index + base)
        base += int(p.window_pass_index.max()) + 1 if p.window_pass_index.size else 0
    return AveragedSpectrum(
        frequency_hz=first.frequency_hz,
        psd=np.asarray(psd, dtype=np.float64),
        sample_rate_hz=first.sample_rate_hz,
        window_samples=first.window_samples,
        nfft=first.nfft,
        enbw_hz=first.enbw_hz,
        resolution_hz=first.resolution_hz,
        band_hz=first.band_hz,
        n_windows=int(n.sum()),
        n_segments=sum(p.n_segments for p in parts),
        n_passes=sum(p.n_passes for p in parts),
        window_pass_index=np.concatenate(shifted),
        window_segment_index=np.concatenate([p.window_segment_index for p in parts]),
        window_start_s=np.concatenate([p.window_start_s for p in parts]),
        window_samples_used=np.concatenate([p.window_samples_used for p in parts]),
        window_peak_frequency_hz=np.vstack([p.window_peak_frequency_hz for p in parts]),
        window_peak_amplitude=np.vstack([p.window_peak_amplitude for p in parts]),
    )
