"""How much to trust a peak of an averaged spectrum, and whether a frequency has changed.

Peak confidence (:func:`assess_peaks`), for each peak of an
:class:`~sim_core.identify.averaging.AveragedSpectrum`, from three documented measures:

* **SNR** against the band's noise floor: ``snr_db = 10 log10(P_peak / floor)`` with
  ``floor = median(P in band) / m(nu)``. The median is robust to the few peaks in the band;
  ``m(nu)`` corrects it to a mean: an average of ``nu`` independent periodograms of a
  Gaussian noise is ``chi^2_{2 nu} / (2 nu)`` distributed, whose median is close to
  ``m(nu) = (1 - 1/(9 nu))^3`` of its mean (Wilson-Hilferty approximation; 0.69 exactly
  for nu = 1, the exponential). ``nu`` is taken as the number of windows (an upper bound:
  50 % overlapped Hann windows are not fully independent, so the correction is slightly too
  small and the SNR a little optimistic). Peak power ``P_peak`` is that of the refined
  amplitude, ``A^2 / (2 ENBW)``. With ``floor_halfwidth_hz > 0`` each peak's floor is the
  median of the bins within that distance of it instead, its main lobe left out
  (:func:`local_floor_psd`), for a coloured band.
* **Prominence**: scipy's topographic prominence of the peak bin in ``10 log10(P)``, in dB:
  how far the peak stands above the higher of the two valleys that separate it from higher
  ground (scipy.signal.peak_prominences).
* **Stability**: the per-window peaks within ``near_hz`` of the averaged peak: their count,
  the fraction of all windows that have one (``support``) and their sample standard
  deviation (``spread_hz``). A real mode reappears in most windows at nearly the same
  frequency; a noise bump does not. The support is what tells them apart: the spread of
  noise peaks scattered uniformly over ``+-near_hz`` is ``near_hz / sqrt(3)``, below
  ``max_spread_hz`` with the defaults; the spread only rejects a peak that wanders.

SNR threshold (:func:`snr_threshold_db`): the level that the largest of the band's
``n_ind = (band width) / (fs / N)`` independent noise bins exceeds with probability
``false_alarm``: with the per-bin false-alarm probability ``false_alarm / n_ind``
(Bonferroni), ``q = F^-1(1 - false_alarm / n_ind)`` of ``chi^2_{2 nu} / (2 nu)``, so
``10 log10(q)`` dB over the floor (8.8 dB for one 12 s window and the 0.3-2 Hz band at 1 %;
4-5 dB for 9 windows), but never less than ``min_snr_db``.

Status: ``"confirmed"`` when all of ``snr_db >= snr_threshold_db``, ``prominence_db >=
min_prominence_db``, at least ``min_windows`` windows averaged, ``support >=
min_support`` and ``spread_hz <= max_spread_hz`` hold; otherwise ``"tentative"``. The
defaults (1 % false alarm, 6 dB, 6 dB, 3 windows, 50 %, 0.04 Hz: about 6 % at L1, half the
bin of a 12 s window) are engineering choices, not a standard; the noise model behind the
threshold is white-ish Gaussian noise, and the band of a car's lateral channel is coloured.

Change detection (:func:`detect_change`), between two sets of estimates of one mode (for
example per-pass frequencies before and after a damage), each summarised as mean, sample
standard deviation and count (:class:`FrequencyEstimate`): the shift ``d = f_after -
f_before`` in Hz and in % of ``f_before``, Welch's statistic ``t = d / sqrt(s1^2/n1 +
s2^2/n2)`` with the Welch-Satterthwaite degrees of freedom (Welch 1947, Biometrika 34), and
its two-sided p-value from Student's t (normal if a set has fewer than two estimates, when
the spread must be given). The shift is significant when ``p < significance_level`` (default
0.01) and ``|d| / f_before >= min_shift_fraction`` (default 0: statistical significance
only; operational monitoring should set it above the environmental variability of the
frequency, often 1-5 % for temperature alone).

Estimates of a campaign of passes (:func:`jackknife_frequency`): one pass alone sees a
mode poorly (on KPH, a single crossing often has no peak near it at all), so per-pass
estimates make a weak test. Instead, the frequency is read off the spectrum averaged over
all ``n`` passes (:func:`~sim_core.identify.averaging.combine`) and its standard error is
the delete-one jackknife's (Quenouille 1956, Tukey 1958; Efron & Tibshirani 1993, "An
Introduction to the Bootstrap", ch. 11): with ``f_(i)`` the estimate from the average
without pass ``i`` and ``f_(.)`` their mean, ``se^2 = (n - 1) / n sum_i (f_(i) -
f_(.))^2``. For a mean of per-pass values this is exactly ``s / sqrt(n)``; for a peak of an
averaged spectrum it is an approximation (the jackknife needs a smooth statistic: a
leave-one-out average whose peak jumps to another lobe inflates ``se``, which errs on the
safe side). It enters :func:`detect_change` as a :class:`FrequencyEstimate` with ``count =
n`` and ``spread = se sqrt(n)``, so the t-test's degrees of freedom are those of ``n``
passes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import peak_prominences
from scipy.stats import chi2, norm
from scipy.stats import t as student_t

from sim_core.config import ConfigBase, param
from sim_core.identify.averaging import AveragedSpectrum, combine
from sim_core.identify.errors import IdentifyError, SpectrumInputError
from sim_core.identify.spectrum import Peak

STATUSES = ("tentative", "confirmed")


@dataclass(frozen=True, kw_only=True)
class ConfidenceConfig(ConfigBase):
    """Thresholds of a confirmed peak (see the module docstring)."""

    false_alarm: float = param(
        0.01,
        doc="probability that noise alone reaches the SNR threshold in the band",
        gt=0.0,
        lt=1.0,
    )
    min_snr_db: float = param(6.0, unit="dB", doc="lowest SNR threshold whatever the averaging")
    min_prominence_db: float = param(
        6.0, unit="dB", doc="topographic prominence of the peak in 10 log10(PSD)", ge=0.0
    )
    near_hz: float = param(
        0.05, unit="Hz", doc="a window's peak this close to the averaged one supports it", gt=0.0
    )
    min_windows: int = param(3, doc="windows averaged before a peak can be confirmed", ge=1)
    min_support: float = param(
        0.5, doc="fraction of windows with a supporting peak", ge=0.0, le=1.0
    )
    max_spread_hz: float = param(
        0.04, unit="Hz", doc="standard deviation of the supporting window peaks", gt=0.0
    )
    floor_halfwidth_hz: float = param(
        0.0,
        unit="Hz",
        doc="the noise floor of a peak: the median PSD within this distance of it, its main "
        "lobe left out (a coloured band); 0: the whole band's median",
        ge=0.0,
    )


@dataclass(frozen=True)
class PeakConfidence:
    """One peak of an averaged spectrum with its confidence measures.

    Attributes:
        frequency_hz: refined peak frequency, Hz.
        psd: peak power spectral density, (unit)^2/Hz.
        noise_floor_psd: the band's floor (corrected median), (unit)^2/Hz.
        snr_db: ``10 log10(psd / noise_floor_psd)``.
        snr_threshold_db: the SNR a confirmed peak needs (:func:`snr_threshold_db`).
        prominence_db: topographic prominence in dB.
        n_windows: windows of the average.
        n_supporting: windows with a peak within ``near_hz``.
        support: ``n_supporting / n_windows``.
        spread_hz: sample standard deviation of the supporting window peaks (inf with
            fewer than two), Hz.
        mean_window_hz: mean of the supporting window peaks (NaN if none), Hz.
        status: "confirmed" or "tentative".
    """

    frequency_hz: float
    psd: float
    noise_floor_psd: float
    snr_db: float
    snr_threshold_db: float
    prominence_db: float
    n_windows: int
    n_supporting: int
    support: float
    spread_hz: float
    mean_window_hz: float
    status: str

    @property
    def confirmed(self) -> bool:
        """The status is "confirmed"."""
        return self.status == "confirmed"


def noise_floor_psd(
    averaged: AveragedSpectrum, band_hz: tuple[float, float] | None = None
) -> float:
    """The band's noise floor: median PSD in the band over ``(1 - 1/(9 nu))^3``, nu =
    number of windows (see the module docstring), (unit)^2/Hz.

    Raises:
        IdentifyError: the band holds no bin.
    """
    mask = averaged.band_mask(band_hz)
    if not np.any(mask):
        raise IdentifyError(f"no spectral bin in the band {band_hz or averaged.band_hz}")
    nu = max(averaged.n_windows, 1)
    return float(np.median(averaged.psd[mask])) / (1.0 - 1.0 / (9.0 * nu)) ** 3


def snr_threshold_db(averaged: AveragedSpectrum, config: ConfidenceConfig | None = None) -> float:
    """The SNR (dB over the floor) that noise alone reaches in the band with probability
    ``false_alarm``, at least ``min_snr_db`` (see the module docstring)."""
    cfg = ConfidenceConfig() if config is None else config
    low, high = averaged.band_hz
    n_ind = max(1, round((high - low) / averaged.resolution_hz))
    nu = max(averaged.n_windows, 1)
    q = float(chi2.isf(cfg.false_alarm / n_ind, 2 * nu)) / (2 * nu)
    return max(cfg.min_snr_db, 10.0 * float(np.log10(q)))


#: The fewest bins a local floor is taken from; fewer fall back to the band's floor.
LOCAL_FLOOR_MIN_BINS = 8


def local_floor_psd(
    averaged: AveragedSpectrum, f_hz: float, halfwidth_hz: float, band_floor: float
) -> float:
    """The noise floor of a peak at ``f_hz``: with ``halfwidth_hz > 0`` the median PSD of
    the band's bins within ``halfwidth_hz`` of it and outside its main lobe (a Hann window's
    ``+-2/T``, ``T = 1.5 / ENBW``), corrected to a mean as the band's floor is
    (:func:`noise_floor_psd`); ``band_floor`` when ``halfwidth_hz`` is 0 or fewer than
    :data:`LOCAL_FLOOR_MIN_BINS` bins are left. For a band whose floor is coloured (a
    car's lateral channel, whose removal residual rises above 1.4 Hz), the band's median
    misstates the floor under a peak at either end."""
    if halfwidth_hz <= 0.0:
        return band_floor
    freq = averaged.frequency_hz
    lobe_hz = 2.0 * averaged.enbw_hz / 1.5
    distance = np.abs(freq - f_hz)
    mask = averaged.band_mask(None) & (distance <= halfwidth_hz) & (distance > lobe_hz)
    if int(np.count_nonzero(mask)) < LOCAL_FLOOR_MIN_BINS:
        return band_floor
    nu = max(averaged.n_windows, 1)
    return float(np.median(averaged.psd[mask])) / (1.0 - 1.0 / (9.0 * nu)) ** 3


def assess_peaks(
    averaged: AveragedSpectrum,
    peaks: Sequence[Peak] | None = None,
    config: ConfidenceConfig | None = None,
) -> list[PeakConfidence]:
    """Confidence of each peak of an averaged spectrum.

    Args:
        averaged: from :func:`~sim_core.identify.averaging.average_psd`.
        peaks: peaks to assess (amplitudes as :meth:`AveragedSpectrum.amplitude_spectrum`);
            default :meth:`AveragedSpectrum.peaks` (the configured band and count).
        config: thresholds; default :class:`ConfidenceConfig()`.
    """
    cfg = ConfidenceConfig() if config is None else config
    found = averaged.peaks() if peaks is None else list(peaks)
    band_floor = noise_floor_psd(averaged)
    threshold_db = snr_threshold_db(averaged, cfg)
    log_psd = 10.0 * np.log10(np.maximum(averaged.psd, np.finfo(np.float64).tiny))
    freq = averaged.frequency_hz
    window_peaks = averaged.window_peak_frequency_hz
    out: list[PeakConfidence] = []
    for peak in found:
        floor = local_floor_psd(averaged, peak.frequency_hz, cfg.floor_halfwidth_hz, band_floor)
        psd_peak = peak.amplitude**2 / (2.0 * averaged.enbw_hz)
        snr_db = 10.0 * np.log10(psd_peak / floor) if floor > 0.0 and psd_peak > 0.0 else 0.0
        nearest = int(np.argmin(np.abs(freq - peak.frequency_hz)))
        lo, hi = max(nearest - 1, 1), min(nearest + 2, freq.size - 1)
        index = lo + int(np.argmax(log_psd[lo:hi]))
        prominence = float(peak_prominences(log_psd, [index])[0][0])
        distance = np.abs(window_peaks - peak.frequency_hz)
        near = np.where(distance <= cfg.near_hz, distance, np.inf)
        # one supporting peak per window at most: the closest
        best = np.argmin(near, axis=1)
        rows = np.flatnonzero(np.isfinite(near[np.arange(near.shape[0]), best]))
        support_hz = window_peaks[rows, best[rows]]
        n_support = int(support_hz.size)
        spread = float(np.std(support_hz, ddof=1)) if n_support >= 2 else float("inf")
        mean_window = float(np.mean(support_hz)) if n_support else float("nan")
        support = n_support / averaged.n_windows if averaged.n_windows else 0.0
        confirmed = (
            snr_db >= threshold_db
            and prominence >= cfg.min_prominence_db
            and averaged.n_windows >= cfg.min_windows
            and support >= cfg.min_support
            and spread <= cfg.max_spread_hz
        )
        out.append(
            PeakConfidence(
                frequency_hz=peak.frequency_hz,
                psd=float(psd_peak),
                noise_floor_psd=floor,
                snr_db=float(snr_db),
                snr_threshold_db=threshold_db,
                prominence_db=prominence,
                n_windows=averaged.n_windows,
                n_supporting=n_support,
                support=float(support),
                spread_hz=spread,
                mean_window_hz=mean_window,
                status="confirmed" if confirmed else "tentative",
            )
        )
    return out


@dataclass(frozen=True)
class FrequencyEstimate:
    """A set of estimates of one modal frequency: mean, spread of one estimate, count.

    Attributes:
        frequency_hz: mean of the estimates, Hz.
        spread_hz: sample standard deviation of one estimate, Hz (>= 0).
        count: number of (independent) estimates, >= 1.
    """

    frequency_hz: float
    spread_hz: float
    count: int

    def __post_init__(self) -> None:
        if not (np.isfinite(self.frequency_hz) and self.frequency_hz > 0.0):
            raise SpectrumInputError(f"frequency_hz = {self.frequency_hz!r} must be > 0")
        if not (np.isfinite(self.spread_hz) and self.spread_hz >= 0.0):
            raise SpectrumInputError(f"spread_hz = {self.spread_hz!r} must be finite and >= 0")
        if self.count < 1:
            raise SpectrumInputError(f"count = {self.count!r} must be >= 1")

    @property
    def standard_error_hz(self) -> float:
        """Standard error of the mean, ``spread / sqrt(count)``, Hz."""
        return self.spread_hz / float(np.sqrt(self.count))

    @classmethod
    def from_samples(cls, frequencies_hz: ArrayLike) -> FrequencyEstimate:
        """Mean, sample standard deviation (ddof = 1; 0 for one value) and count of finite
        values (e.g. one frequency per pass)."""
        values = np.asarray(frequencies_hz, dtype=np.float64).ravel()
        values = values[np.isfinite(values)]
        if values.size == 0:
            raise IdentifyError("no finite frequency estimate")
        spread = float(np.std(values, ddof=1)) if values.size >= 2 else 0.0
        return cls(float(np.mean(values)), spread, int(values.size))

    @classmethod
    def from_jackknife(cls, full_hz: float, leave_one_out_hz: ArrayLike) -> FrequencyEstimate:
        """The estimate ``full_hz`` from all ``n`` records with the delete-one jackknife's
        standard error from the ``n`` leave-one-out estimates (module docstring): ``count =
        n``, ``spread = se sqrt(n)``.

        Raises:
            IdentifyError: fewer than two leave-one-out estimates, or one is not finite.
        """
        values = np.asarray(leave_one_out_hz, dtype=np.float64).ravel()
        if values.size < 2 or not np.all(np.isfinite(values)):
            raise IdentifyError(
                f"the jackknife needs two or more finite leave-one-out estimates, got {values}"
            )
        n = values.size
        se = float(np.sqrt((n - 1) / n * np.sum((values - values.mean()) ** 2)))
        return cls(float(full_hz), se * float(np.sqrt(n)), int(n))


def jackknife_frequency(
    passes: Sequence[AveragedSpectrum], near_hz: float, *, window_fraction: float = 0.1
) -> FrequencyEstimate:
    """A mode's frequency from the spectrum averaged over ``passes``, with the jackknife's
    standard error over the passes (module docstring).

    The frequency is the largest refined peak of the pooled spectrum within
    ``near_hz (1 +- window_fraction)``; each leave-one-out pool is searched in the same
    window.

    Raises:
        IdentifyError: fewer than two passes, or a pool has no peak in the window.
        SpectrumInputError: the spectra are on different grids.
    """
    if len(passes) < 2:
        raise IdentifyError(f"the jackknife needs two or more passes, got {len(passes)}")
    if not (near_hz > 0.0 and 0.0 < window_fraction < 1.0):
        raise SpectrumInputError(
            f"near_hz = {near_hz!r} must be > 0 and window_fraction = {window_fraction!r} "
            "in (0, 1)"
        )
    band = (near_hz * (1.0 - window_fraction), near_hz * (1.0 + window_fraction))

    def peak_of(pool: Sequence[AveragedSpectrum]) -> float:
        (peak,) = combine(*pool).peaks(band, count=1)
        return peak.frequency_hz

    full = peak_of(passes)
    leave_one_out = [
        peak_of([p for j, p in enumerate(passes) if j != i]) for i in range(len(passes))
    ]
    return FrequencyEstimate.from_jackknife(full, leave_one_out)


@dataclass(frozen=True, kw_only=True)
class ChangeConfig(ConfigBase):
    """When a frequency shift counts as significant (see the module docstring)."""

    significance_level: float = param(
        0.01, doc="two-sided p-value below which a shift is significant", gt=0.0, lt=1.0
    )
    min_shift_fraction: float = param(
        0.0, doc="smallest relative shift |df|/f that counts (0: any)", ge=0.0
    )


@dataclass(frozen=True)
class FrequencyChange:
    """The shift of a frequency between two sets of estimates.

    Attributes:
        before, after: the two sets.
        shift_hz: ``after - before``, Hz.
        shift_percent: ``100 shift / before``, %.
        z_score: Welch's statistic ``shift / sqrt(se1^2 + se2^2)`` (inf if both spreads are
            zero and the shift is not).
        dof: Welch-Satterthwaite degrees of freedom (inf: normal reference).
        p_value: two-sided.
        significant: ``p_value < significance_level`` and the relative shift reaches
            ``min_shift_fraction``.
    """

    before: FrequencyEstimate
    after: FrequencyEstimate
    shift_hz: float
    shift_percent: float
    z_score: float
    dof: float
    p_value: float
    significant: bool


def detect_change(
    before: FrequencyEstimate, after: FrequencyEstimate, config: ChangeConfig | None = None
) -> FrequencyChange:
    """Shift, Welch statistic and significance between two sets of estimates of one mode."""
    cfg = ChangeConfig() if config is None else config
    shift = after.frequency_hz - before.frequency_hz
    v1 = before.standard_error_hz**2
    v2 = after.standard_error_hz**2
    variance = v1 + v2
    if variance > 0.0:
        z = shift / float(np.sqrt(variance))
    else:
        z = 0.0 if shift == 0.0 else float(np.copysign(np.inf, shift))
    if before.count >= 2 and after.count >= 2 and variance > 0.0:
        dof = variance**2 / (v1**2 / (before.count - 1) + v2**2 / (after.count - 1))
        p = float(2.0 * student_t.sf(abs(z), dof))
    else:
        dof = float("inf")
        p = float(2.0 * norm.sf(abs(z)))
    relative = abs(shift) / before.frequency_hz
    significant = p < cfg.significance_level and relative >= cfg.min_shift_fraction
    return FrequencyChange(
        before=before,
        after=after,
        shift_hz=float(shift),
        shift_percent=float(100.0 * shift / before.frequency_hz),
        z_score=float(z),
        dof=float(dof),
        p_value=p,
        significant=bool(significant),
    )
