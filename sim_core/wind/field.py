"""Spatially correlated turbulence along the deck by spectral representation (eqs. 8, 10).

Eq. 8 of the seed (Xu et al. 2003, after Shinozuka and Deodatis) simulates the gust
component at N_s points ``x_j`` as a double sum over the points and the frequencies (the
seed calls its along-wind gust ``w_j``; here that is ``u`` and ``w`` is the vertical gust,
simulated the same way with its own spectrum and independent phases). In the form used
here (Deodatis 1996, "Simulation of ergodic multivariate stochastic processes", J. Eng.
Mech. 122(8), 778-787), with one-sided spectra per Hz::

    u_j(t) = sum_{m=1..j} sum_{l=0..N_f-1} sqrt(2 S(n_ml) dn) L_jm(n_ml) cos(2 pi n_ml t + phi_ml)

* ``n_ml = (l + m / N_s) dn`` are Deodatis' double-indexed frequencies (omega_ml =
  (l - 1 + m/N_s) d_omega with 1-based l): each column m of the decomposition gets its own,
  shifted comb, which makes every point's process ergodic in mean and correlation over the
  full period (below) and keeps n = 0 out of the sum.
* The amplitude squared ``2 S(n_ml) dn`` is taken as twice the integral of S over the cell
  ``[l dn, (l + 1) dn]`` that holds n_ml (8-point Gauss-Legendre), so that every column
  carries exactly the variance of the band ``[0, N_f dn]``; the point value S(n_ml) dn
  overestimates it by about S(0) dn / 2 (4 % for the KPH preset's u with dn = 1/600 Hz)
  because column 1, which dominates where the coherence is high, samples the left end of
  each cell.
* ``phi_ml`` are independent phases uniform on [0, 2 pi), drawn from the Generator passed in.
* ``L(n)`` is the lower Cholesky factor of the coherence matrix ``Gamma_jk(n) =
  exp(-lambda n |x_j - x_k| / V0)`` (eq. 10b), so that the cross-spectra are
  ``sqrt(S_j S_k) Gamma_jk``. For points on a line, sorted by x, the exponential coherence
  is the correlation of a Markov chain and its Cholesky factor has the closed form::

      L_jm = exp(-a (x_j - x_m)) * s_m,  a = lambda n / V0,  s_1 = 1,
      s_m = sqrt(1 - exp(-2 a (x_m - x_{m-1})))  for m >= 2, j >= m,

  which for equal spacing (C = exp(-a dx)) is exactly the seed's eq. 10a:
  ``G_j1 = C^(j-1)`` and ``G_jm = C^(j-m) sqrt(1 - C^2)``. It equals numpy's Cholesky of
  the full matrix for any 1D point set (a test checks both), costs O(N_s^2) per frequency
  and, unlike a numerical factorisation, does not fail as n -> 0 where Gamma -> all ones.
* Row normalisation. Each column m evaluates L at its own frequencies n_ml, so the squares
  ``sum_m L_jm(n_ml)^2`` of row j in cell l are not exactly 1 (they are at one frequency):
  column 1, at the low end of the cell, carries the most correlated share. For the KPH
  preset's u, whose variance lies mostly below 0.05 Hz where the coherence over the deck
  changes fast, that made the last of 50 stations 5 % too energetic (the first exact).
  Every row j of cell l is therefore divided by ``sqrt(sum_m L_jm(n_ml)^2)``: each
  station's ensemble variance in each cell is then exactly the target's, and the
  co-coherence (a ratio of cross- to auto-spectra) is unchanged.

FFT evaluation. With the time step ``dt = 1 / (M dn)``, ``M >= 2 N_f`` samples per base
period ``T = 1 / dn`` and ``t_p = p dt``::

    2 pi n_ml t_p = 2 pi l p / M + 2 pi m p / (N_s M)

so for every column m the sum over l is one inverse FFT of length M of the coefficients
``B_jm,l = sqrt(2 S dn) L_jm exp(i phi_ml)`` (zero for l >= N_f), evaluated at
``q = p mod M`` and multiplied by the phase ``exp(i 2 pi m p / (N_s M))``. The cost is
at most about N_s^2 / 2 FFTs of length M, i.e. O(N_s^2 N_f log N_f), instead of
O(N_s^2 N_f N_t) for the direct double sum (:meth:`SpectralWindGenerator.direct_sum`, kept
as the reference). Less for blocks of K << M samples: all components share the factor
(built once per column, one exponential per element), and the factor of row j decays with
frequency as ``exp(-a (x_j - x_m))``, below ``exp(-41)`` (round-off, bound in
``_TRUNCATION_EXPONENT``) after ``L_j ~ 41 V0 / (lambda dn (x_j - x_m))`` lines; a row with
``L_j + K`` well below M is summed at the K samples only by the chirp-z transform (two FFTs
of length about ``L_j + K``; Rabiner, Schafer & Rader 1969, "The chirp z-transform
algorithm", IEEE Trans. Audio Electroacoust. 17(2)). The field is evaluated in blocks of K =
1024 samples aligned on multiples of K from sample 0 (``_BLOCK_SAMPLES``): which rows go
through which sum depends on the block, not on the span a caller asks for, so every span
gives the same samples bit for bit. For the KPH preset (52 points, M = 12000) that leaves
full FFTs to the rows j = m and m + 1, and a crossing's block costs about a third of the full
evaluation. A span of several blocks shares the factors and the FFTs of length M (they do
not depend on where a block starts), but not the chirp-z sums: a full period (twelve blocks)
costs about twice as much as one full-FFT evaluation of it, the method without blocks.
Consistency: ``dt`` and ``T`` fix ``M = T / dt``; the cut-off ``N_f dn`` must not
exceed the Nyquist frequency ``M dn / 2``. When it equals it (the KPH preset: 10 Hz at
20 Hz), the last column's top line sits at Nyquist, where a sampled cosine keeps only
``cos(phi)`` of its amplitude; that line holds about 1e-6 of u's variance.

Periodicity. The field repeats with the period ``T0 = N_s T = N_s / dn`` (Deodatis 1996:
all frequencies are multiples of dn / N_s), not with the base period ``T = 2 pi / d_omega``
(after T each column's part comes back rotated in phase by 2 pi m / N_s). Any time span
can therefore be generated in chunks (:meth:`SpectralWindGenerator.generate` takes an
absolute start time), seamlessly; each chunk of up to T costs one set of FFTs, and a run
longer than T0 (8.3 h for the KPH preset) sees the same field again. The field is
stationary and Gaussian only asymptotically (a finite sum of cosines with random phases).
Ergodicity holds over T0; over one base period a point's sample variance scatters from
seed to seed (about 7 % rms for u on the KPH preset, where half the variance lies below
0.025 Hz), which is why :mod:`sim_core.wind.statistics` comparisons average over seeds.
Choosing dn = 1/T with T the record length keeps the lines of every column 1/T apart
(a coarser dn, e.g. T0 = record, would leave the low-frequency content of the highly
coherent column 1 on a few widely spaced lines).

Single-indexed frequencies (``WindConfig.frequency_indexing = "single"``). The classic
form of the method (Shinozuka & Deodatis 1991, "Simulation of stochastic processes by
spectral representation", Appl. Mech. Rev. 44(4), 191-204; Shinozuka & Deodatis 1996,
"Simulation of multi-dimensional Gaussian stochastic fields by spectral representation",
Appl. Mech. Rev. 49(1), 29-53; pyconturb's comb too) uses one comb for all columns::

    u_j(t) = sum_{l=1..N_f} Re[ Y_jl exp(i 2 pi n_l t) ],   n_l = l dn,
    Y_jl = sqrt(2 P_l) sum_{m=1..j} L_jm(n_l) xi_ml,        xi_ml = exp(i phi_ml)

* ``n_l = l dn`` for ``l = 1 .. N_f``, and ``P_l`` is the variance (``cell_variances``,
  the same quadrature as above) of the cell centred on the line, ``[(l - 1/2) dn,
  (l + 1/2) dn]``, the first cell reaching down to 0 (``[0, 3/2 dn]``) and the last one
  ending at the cut-off N_f dn: the band variance is again exact and each line sits at
  the midpoint of its cell (but the first and the last), so the ensemble PSD carries no
  O(dn) shift. (With the cells ``[(l - 1) dn, l dn]``, lines at the upper cell ends, the
  PSD is that of ``S(n - dn / 2)``: over 32 seeds of the KPH preset's u it came out 6 %
  (0.01 Hz) to 1 % (0.2 Hz) above the centred cells' figures, which agree with the double
  comb's.) Integer
  multiples of dn keep n = 0 out of the sum (a line at n = 0 would turn its variance into
  a constant offset of each sample) and keep the period at 1/dn (lines at the midpoints
  of the cells ``[(l - 1) dn, l dn]`` would double it, the field changing sign after 1/dn).
* At a single frequency, the closed-form factor above needs no row normalisation: its
  rows have unit norm exactly. The coherent coefficients are the Markov recursion over the
  points sorted by x::

      Y_1l = sqrt(2 P_l) xi_1l,
      Y_jl = rho_jl Y_(j-1)l + sqrt(1 - rho_jl^2) sqrt(2 P_l) xi_jl,
      rho_jl = exp(-a_l (x_j - x_(j-1))),  a_l = lambda n_l / V0,

  which is ``L(n_l) B_l`` exactly (``B_ml = sqrt(2 P_l) xi_ml``), evaluated for all
  frequencies at once in N_s steps, O(N_s N_f) in all.
* FFT: with ``t_p = p dt`` and ``M dt = 1/dn``, ``n_l t_p = l p / M``: each point is one
  real inverse FFT of length M (scipy.fft.irfft of the half spectrum ``Y_jl / 2``, the
  line at Nyquist, if ``N_f = M / 2``, entering with ``Re Y``: a sampled cosine at Nyquist
  keeps only that part). N_s FFTs of length M instead of about N_s^2 / 2 complex ones.
* Period 1/dn = ``period_s`` (all frequencies are multiples of dn). Chunks join seamlessly
  as above; a run longer than ``period_s`` sees the same field again.
* What it gives up. The ensemble statistics are the same as the double-indexed method's
  (cross-spectra ``sqrt(S_j S_k) Gamma_jk`` line by line, Gaussian asymptotically), but a
  single sample is not ergodic in correlation (Deodatis 1996): the time average of
  ``u_j u_k`` over the period is ``sum_l Re(Y_jl conj(Y_kl)) / 2``, a random quantity
  whose mean only is the target (only the first point's variance comes out exact, since
  ``|Y_1l|^2 = 2 P_l``), whereas the double-indexed field's averages over its period
  T0 = N_s / dn are exact. And the period is N_s times shorter (600 s instead of 8.3 h for
  the KPH preset), so runs longer than 1/dn repeat sooner. Over one record of 1/dn both
  methods' sample statistics scatter from seed to seed; compare over seeds.

Assumptions: the gust components are independent of each other (no u-w cross-spectrum);
every component uses the coherence of eq. 10b with the same decay; the points lie on a
line (the deck axis and the vehicles' path, both at the deck height; a lane's lateral
offset of a few metres along the wind is neglected).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.fft
from numpy.typing import ArrayLike, NDArray

from sim_core.kernels import field as field_kernels
from sim_core.wind.config import WindConfig
from sim_core.wind.errors import WindInputError, WindTimeRangeError
from sim_core.wind.spectra import Component, cell_variances, shear_velocity, spectrum

FloatArray = NDArray[np.float64]

#: Floor on the exponents of the coherence factor's exponentials (``exp(-600)`` is about
#: 3e-261): a smaller value changes no sum beyond round-off, while exponentials that
#: underflow (below about -708) are some 30 to 300 times slower in numpy, and their
#: subnormal results slow every product and FFT that they enter.
_EXPONENT_FLOOR = -600.0

#: Lines whose row-normalised factor lies below ``exp(-41)`` (about 1.6e-18) in a row are
#: left out of that row's sum (:meth:`SpectralWindGenerator._double_series`): with
#: ``sum_l |B_ml|^2 = 2 sigma^2`` (sigma^2 the band variance) and s_m <= 1, the left-out
#: terms of the N_s columns add up to less than ``N_s sqrt(2 N_f) 1.6e-18 sigma`` (1e-14 of
#: the rms sigma for the KPH preset), i.e. round-off.
_TRUNCATION_EXPONENT = -41.0

#: The double comb is evaluated in blocks of this many samples, aligned on its multiples from
#: sample 0 (:meth:`SpectralWindGenerator._double_blocks`): how a block is summed (which
#: rows by chirp-z, how they are batched) depends on its span, so a sample's value then
#: depends on its index alone, not on the span asked for, and an offline run and the wind
#: node's chunks agree bit for bit.
_BLOCK_SAMPLES = 1024

#: Rows of a column per chirp-z sum (padded to its widest row).
_CHIRP_ROWS = 2

#: Chirp-z sums of one FFT length (from any columns) per FFT call.
_CHIRP_BATCH = 8

#: Rows per batch of the row norms (each batch over its widest row's lines).
_NORM_ROWS = 8

#: A row is summed by the chirp-z transform when its two FFTs of length P cost less than
#: this fraction of one FFT of length M (in units of ``n log2 n``; tuned on one core).
_CHIRP_COST_RATIO = 1.0


def coherence_cholesky(
    x_m: ArrayLike, n_hz: ArrayLike, *, mean_speed_mps: float, decay: float
) -> FloatArray:
    """Closed-form lower Cholesky factor of the exponential coherence matrix (eq. 10).

    Args:
        x_m: point stations, shape (N,), strictly increasing or with repeats (a repeated
            point is perfectly correlated with the previous one).
        n_hz: frequencies, shape (F,).
        mean_speed_mps: V0.
        decay: lambda of eq. 10b.

    Returns:
        L with shape (F, N, N), lower triangular, ``L[f] @ L[f].T = Gamma(n_f)``.
    """
    x = _stations(x_m, sorted_required=True)
    n = np.atleast_1d(np.asarray(n_hz, dtype=float))
    a = decay * n / mean_speed_mps
    lag = x[:, None] - x[None, :]
    lower = lag >= 0.0
    gaps = np.diff(x, prepend=x[0])
    scale = np.sqrt(-np.expm1(-2.0 * a[:, None] * gaps[None, :]))
    scale[:, 0] = 1.0
    factor = np.exp(-a[:, None, None] * np.where(lower, lag, 0.0)[None]) * scale[:, None, :]
    return np.where(lower[None], factor, 0.0)


def _stations(x_m: ArrayLike, *, sorted_required: bool) -> FloatArray:
    x = np.asarray(x_m, dtype=float)
    if x.ndim != 1 or x.size == 0:
        raise WindInputError(f"x_m must be a non-empty 1D array, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise WindInputError(f"x_m holds non-finite stations: {x[~np.isfinite(x)][:3]}")
    if sorted_required and np.any(np.diff(x) < 0.0):
        raise WindInputError("x_m must be sorted in increasing order")
    return x


def _chirp_size_limit(fft_cost: float, ratio: float) -> int:
    """Largest length P whose two FFTs (chirp-z) cost less than ``ratio`` times one FFT
    of cost ``fft_cost``, costs in units of ``n log2 n`` (bisection)."""
    low, high = 1, max(2, math.ceil(fft_cost))
    while high - low > 1:
        middle = (low + high) // 2
        if 2.0 * middle * math.log2(middle) < ratio * fft_cost:
            low = middle
        else:
            high = middle
    return low


def _chirp_kernel(m_len: int, n_samples: int, length: int) -> NDArray[np.complex128]:
    """FFT of the chirp ``exp(-i pi n^2 / M)`` wrapped onto ``length`` points, over length.

    Index i holds n = i for i < K and n = i - length above (the lags -(length - K) ..
    K - 1 of the chirp-z convolution); the factor 1 / length stands for the inverse FFT's.
    """
    n = np.arange(length, dtype=np.int64)
    n = np.where(n < n_samples, n, n - length)
    chirp = np.exp((-1j * np.pi / m_len) * np.mod(n * n, 2 * m_len))
    return np.asarray(np.fft.fft(chirp) / length, dtype=np.complex128)


#: The gust components in the order of the sampling kernels' stack.
_COMPONENTS = ("u", "v", "w")


@dataclass(frozen=True)
class WindSample:
    """Gust components at a set of points and one instant, m/s, each of the points' shape.

    ``u`` along the mean wind (map ``direction_sign * y``), ``v`` along the deck (map +x),
    ``w`` up (map +z); fluctuations about the mean speed.
    """

    u: FloatArray
    v: FloatArray
    w: FloatArray


@dataclass(frozen=True)
class SampledWindField:
    """A wind field sampled on a time grid at stations along the deck.

    The simulator and the ROS wind node exchange the field in this form and interpolate it
    linearly in time and space (:meth:`sample`).

    Attributes:
        t_s: sample times, shape (K,), strictly increasing, s.
        x_m: stations along the deck (map x), shape (N,), strictly increasing, m.
        u_mps, v_mps, w_mps: gust components, shape (K, N), m/s (see :class:`WindSample`).
        mean_speed_mps: V0, m/s.
        direction_sign: the mean wind blows toward ``direction_sign * y`` of map.
        height_m: height of the stations above ground, m.
    """

    t_s: FloatArray
    x_m: FloatArray
    u_mps: FloatArray
    v_mps: FloatArray
    w_mps: FloatArray
    mean_speed_mps: float
    direction_sign: int = 1
    height_m: float = 30.0
    _stack: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=float)
        x = np.asarray(self.x_m, dtype=float)
        if t.ndim != 1 or t.size < 1 or np.any(np.diff(t) <= 0.0):
            raise WindInputError(f"t_s must be a strictly increasing 1D array, shape {t.shape}")
        if x.ndim != 1 or x.size < 1 or np.any(np.diff(x) <= 0.0):
            raise WindInputError(f"x_m must be a strictly increasing 1D array, shape {x.shape}")
        arrays = []
        for name in (f"{c}_mps" for c in _COMPONENTS):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (t.size, x.size):
                raise WindInputError(
                    f"{name} has shape {value.shape}, expected (len(t_s), len(x_m)) = "
                    f"({t.size}, {x.size})"
                )
            if not np.all(np.isfinite(value)):
                raise WindInputError(f"{name} holds non-finite values")
            object.__setattr__(self, name, value)
            arrays.append(value)
        if self.direction_sign not in (1, -1):
            raise WindInputError(f"direction_sign = {self.direction_sign!r} must be 1 or -1")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "x_m", x)
        object.__setattr__(self, "_stack", np.stack(arrays))

    @property
    def t_start_s(self) -> float:
        """First sample time, s."""
        return float(self.t_s[0])

    @property
    def t_end_s(self) -> float:
        """Last sample time, s."""
        return float(self.t_s[-1])

    def sample(self, t_s: ArrayLike, x_m: ArrayLike) -> WindSample:
        """Gusts at times ``t_s`` and stations ``x_m`` (broadcast together), bilinear.

        Stations outside ``[x_m[0], x_m[-1]]`` take the end station's value (a vehicle on an
        approach span sees the wind at the abutment); times outside the sampled span raise.

        Raises:
            WindTimeRangeError: if a time lies outside ``[t_start_s, t_end_s]``.
        """
        t, x = np.broadcast_arrays(np.asarray(t_s, dtype=float), np.asarray(x_m, dtype=float))
        self._check_points(t, x)
        value = np.empty((3, t.size))
        field_kernels.bilinear(
            self.t_s,
            self.x_m,
            self._stack,
            np.ascontiguousarray(t, dtype=np.float64).ravel(),
            np.ascontiguousarray(x, dtype=np.float64).ravel(),
            value,
        )
        value = value.reshape(3, *t.shape)
        return WindSample(u=value[0], v=value[1], w=value[2])

    def sample_grid(
        self, t_s: ArrayLike, x_m: ArrayLike, components: tuple[str, ...] = ("u", "v", "w")
    ) -> FloatArray:
        """The gust ``components`` (K, B, P), m/s, at every time t_s (B,) and station x_m
        (P,): :meth:`sample`'s numbers at ``t_s[:, None]``, ``x_m[None, :]``, each time's
        and station's interval found once.

        Raises:
            WindTimeRangeError: if a time lies outside ``[t_start_s, t_end_s]``.
        """
        t = np.ascontiguousarray(t_s, dtype=np.float64).ravel()
        x = np.ascontiguousarray(x_m, dtype=np.float64).ravel()
        self._check_points(t, x)
        which = np.array([_COMPONENTS.index(c) for c in components], dtype=np.intp)
        value = np.empty((which.size, t.size, x.size))
        field_kernels.bilinear_grid(self.t_s, self.x_m, self._stack, which, t, x, value)
        return value

    def _check_points(self, t: FloatArray, x: FloatArray) -> None:
        """Finite times and stations, the times within the field's span."""
        if np.any(~np.isfinite(t)) or np.any(~np.isfinite(x)):
            raise WindInputError("sample times and stations must be finite")
        tolerance = 1e-9 * max(1.0, abs(self.t_end_s))
        if t.size and (t.min() < self.t_start_s - tolerance or t.max() > self.t_end_s + tolerance):
            raise WindTimeRangeError(
                f"wind asked for t in [{t.min():.6g}, {t.max():.6g}] s but the field holds "
                f"[{self.t_start_s:.6g}, {self.t_end_s:.6g}] s"
            )

    def velocity_map(self, t_s: ArrayLike, x_m: ArrayLike) -> FloatArray:
        """Total wind velocity (mean + gust) in map axes, shape (..., 3), m/s.

        map x = v, map y = direction_sign * (V0 + u), map z = w.
        """
        gust = self.sample(t_s, x_m)
        along = self.direction_sign * (self.mean_speed_mps + gust.u)
        return np.stack([gust.v, along, gust.w], axis=-1)


class SpectralWindGenerator:
    """Seeded, stationary gust field at given stations by the FFT spectral representation.

    See the module docstring for the equations, periodicity and the FFT evaluation of
    both frequency combs (``config.frequency_indexing``): ``"double"``, Deodatis' (1996)
    double-indexed frequencies, up to about N_s^2 / 2 complex FFTs, each sample ergodic over
    its period N_s / dn; ``"single"``, one comb n_l = l dn (l = 1 .. N_f) for all points
    (Shinozuka & Deodatis 1991), N_s real FFTs, period 1 / dn, the same ensemble
    statistics but no per-sample ergodicity in correlation. Velocities are in m/s,
    frequencies in Hz (one-sided spectra per Hz), times in s, stations in m. The single
    comb draws every component's phases here but builds a component's table and its one
    period of samples (N x M floats, kept) on first use.

    Args:
        config: spectra, coherence, sampling (``sample_rate_hz``, ``cutoff_hz``,
            ``period_s``), the frequency comb (``frequency_indexing``) and which
            components to simulate (u and w always, v when ``along_deck_gust``).
        rng: source of the random phases; the same seed gives the same field. Both combs
            draw the same phases (one per sorted point and frequency line, per component).
        x_m: stations (map x, m), any order, shape (N,); defaults to
            ``config.stations_m``.

    Attributes:
        frequency_indexing: ``"double"`` or ``"single"``.
        frequencies_hz: the lines, Hz: shape (N, N_f), row m the comb n_ml of column m
            (double), or shape (N_f,), n_l = l dn (single).
        cell_edges_hz: the N_f + 1 edges of the frequency cells whose variances (integrals
            of S) the lines carry, Hz: ``l dn`` (double), ``0, 3/2 dn, 5/2 dn, ...,
            (N_f - 1/2) dn, N_f dn`` (single).
        frequency_step_hz: dn = 1 / ``config.period_s``, Hz.
        sample_count: M, samples per base period 1 / dn.
        n_frequencies: N_f, lines per comb.
    """

    def __init__(
        self, config: WindConfig, rng: np.random.Generator, x_m: ArrayLike | None = None
    ) -> None:
        x = _stations(config.stations_m if x_m is None else x_m, sorted_required=False)
        if config.frequency_indexing not in ("double", "single"):
            raise WindInputError(
                f"frequency_indexing = {config.frequency_indexing!r} is not one of "
                "['double', 'single']"
            )
        self._config = config
        self.frequency_indexing = config.frequency_indexing
        self._order = np.argsort(x, kind="stable")
        self._x_sorted = x[self._order]
        self._x = x
        self.n_points = x.size
        self.sample_count = round(config.sample_rate_hz * config.period_s)
        self.n_frequencies = math.floor(config.cutoff_hz * config.period_s + 1e-9)
        self.frequency_step_hz = 1.0 / config.period_s
        self.dt_s = 1.0 / config.sample_rate_hz
        self.shear_velocity_mps = shear_velocity(
            config.mean_speed_mps, config.height_m, config.roughness_m, config.von_karman
        )
        self.components: tuple[Component, ...] = (
            ("u", "v", "w") if config.along_deck_gust else ("u", "w")
        )
        single = self.frequency_indexing == "single"
        if single:
            self.frequencies_hz = (
                np.arange(1, self.n_frequencies + 1, dtype=np.float64) * self.frequency_step_hz
            )
        else:
            columns = np.arange(1, self.n_points + 1)[:, None]
            self.frequencies_hz = (
                np.arange(self.n_frequencies)[None, :] + columns / self.n_points
            ) * self.frequency_step_hz
            norm = self._row_norms()
            self._row_scale = 1.0 / np.sqrt(norm)
            # log(1 / sqrt(norm)), folded into the exponent of the factor by component.
            self._log_row_scale = -0.5 * np.log(norm)
            self._log_row_scale_max = self._log_row_scale.max(axis=1)
        table_shape = (self.n_points, self.n_frequencies)
        # Uncorrelated coefficients B_ml (row m: column m, i.e. the m-th sorted point).
        self._coefficients: dict[str, NDArray[np.complex128]] = {}
        # Single indexing: (cell variances P_l, phases phi_ml) drawn here, in the same
        # order as for the double comb; tables and one period of the series (sorted rows)
        # are built on first use of a component.
        self._draws: dict[str, tuple[FloatArray, FloatArray]] = {}
        self._series: dict[str, FloatArray] = {}
        self._rank = np.argsort(self._order, kind="stable")
        if single:
            # Cells centred on the lines l dn; the first reaches down to 0, the last ends
            # at the cut-off N_f dn.
            inner = np.arange(1, self.n_frequencies, dtype=np.float64) + 0.5
            steps = np.concatenate(([0.0], inner, [float(self.n_frequencies)]))
        else:
            steps = np.arange(self.n_frequencies + 1)
        self.cell_edges_hz: FloatArray = np.asarray(
            steps * self.frequency_step_hz, dtype=np.float64
        )
        edges = self.cell_edges_hz
        for name in self.components:
            power = cell_variances(
                name,
                edges,
                mean_speed_mps=config.mean_speed_mps,
                height_m=config.height_m,
                shear_velocity_mps=self.shear_velocity_mps,
                vertical_form=config.vertical_spectrum,  # type: ignore[arg-type]
            )
            amplitude = np.broadcast_to(np.sqrt(2.0 * power), table_shape)
            phase = rng.uniform(0.0, 2.0 * np.pi, size=table_shape)
            if single:
                self._draws[name] = (power, phase)
            else:
                self._coefficients[name] = amplitude * np.exp(1j * phase)

    @property
    def x_m(self) -> FloatArray:
        """Stations in the order given, m."""
        return self._x.copy()

    @property
    def period_s(self) -> float:
        """Period of the simulated field, s: N_s / dn (double) or 1 / dn (single)."""
        if self.frequency_indexing == "single":
            return self._config.period_s
        return self.n_points * self._config.period_s

    @property
    def block_s(self) -> float:
        """Span that costs one evaluation, s: the double comb sums aligned blocks of
        ``_BLOCK_SAMPLES`` samples from t = 0 (ask for spans on that grid, as the wind node
        does); the single comb builds its whole period at once, so its period."""
        if self.frequency_indexing == "single":
            return self._config.period_s
        return _BLOCK_SAMPLES * self.dt_s

    def target_psd(self, component: Component, n_hz: ArrayLike) -> FloatArray:
        """Target one-sided PSD per Hz of ``component`` (eq. 9), (m/s)^2/Hz."""
        return spectrum(
            component,
            n_hz,
            mean_speed_mps=self._config.mean_speed_mps,
            height_m=self._config.height_m,
            shear_velocity_mps=self.shear_velocity_mps,
            vertical_form=self._config.vertical_spectrum,  # type: ignore[arg-type]
        )

    def _decay_and_scale(
        self, m: int, n_hz: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """``a = lambda n / V0`` and ``s_m`` of the closed-form factor for column m (0-based)
        at the frequencies ``n_hz`` (by default column m's own comb n_ml), each (N_f,)."""
        x = self._x_sorted
        n = self.frequencies_hz[m] if n_hz is None else n_hz
        a = self._config.coherence_decay * n / self._config.mean_speed_mps
        gap = np.inf if m == 0 else x[m] - x[m - 1]
        return a, np.sqrt(-np.expm1(-2.0 * a * gap))

    def _unit_column(self, m: int, n_hz: FloatArray | None = None) -> FloatArray:
        """Column m (0-based) of L, shape (N - m, N_f), sorted rows, at the frequencies
        ``n_hz`` (shape (N_f,)); by default column m's own comb n_ml (double)."""
        x = self._x_sorted
        a, scale = self._decay_and_scale(m, n_hz)
        return np.exp(-np.outer(x[m:] - x[m], a)) * scale[None, :]

    def _row_norms(self) -> FloatArray:
        """``sum_m L_jm(n_ml)^2`` for every sorted row j and line l, shape (N, N_f) (double).

        Column by column as ``exp(-2 a_ml (x_j - x_m)) s_ml^2``, a few rows at a time, each
        batch over the lines where some of its terms exceed ``exp(2 _TRUNCATION_EXPONENT)``
        (:meth:`_needed_lines`; the terms left out change no norm beyond round-off).
        """
        x = self._x_sorted
        n_s, n_f = self.n_points, self.n_frequencies
        norm = np.zeros((n_s, n_f))
        work = np.empty(n_s * n_f)
        for m in range(n_s):
            a, scale = self._decay_and_scale(m)
            weight = scale * scale
            needed = self._needed_lines(m, np.zeros(n_s - m))
            for begin in range(0, n_s - m, _NORM_ROWS):
                end = min(begin + _NORM_ROWS, n_s - m)
                width = int(needed[begin:end].max())
                part = work[: (end - begin) * width].reshape(end - begin, width)
                np.multiply.outer(x[m + begin : m + end] - x[m], -2.0 * a[:width], out=part)
                np.maximum(part, _EXPONENT_FLOOR, out=part)
                np.exp(part, out=part)
                part *= weight[None, :width]
                norm[m + begin : m + end, :width] += part
        return norm

    def _needed_lines(self, m: int, log_scale: FloatArray) -> FloatArray:
        """Lines per row j >= m of column m (0-based) holding all the terms
        ``exp(log_scale_j - a_ml (x_j - x_m))`` that reach ``exp(_TRUNCATION_EXPONENT)``.

        With ``a_ml = rate (l + (m + 1) / N_s)`` (``rate = lambda dn / V0``), a term
        reaches it for ``l + (m + 1) / N_s <= (log_scale_j - _TRUNCATION_EXPONENT) /
        (rate (x_j - x_m))``; one line is added for safety. Shape (N - m,), floats holding
        integers in [0, N_f]; N_f where x_j = x_m.
        """
        n_s, n_f = self.n_points, self.n_frequencies
        rate = self._config.coherence_decay * self.frequency_step_hz / self._config.mean_speed_mps
        gap = self._x_sorted[m:] - self._x_sorted[m]
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = (log_scale - _TRUNCATION_EXPONENT) / (rate * gap)
        needed = np.clip(np.floor(bound - (m + 1) / n_s) + 2.0, 0.0, n_f)
        needed[~np.isfinite(bound)] = n_f
        return needed

    def _scaled_exponential(
        self,
        m: int,
        rows: slice | None = None,
        n_lines: int | None = None,
        out: FloatArray | None = None,
    ) -> FloatArray:
        """``exp(-a_ml (x_j - x_m)) / sqrt(sum_k L_jk(n_ml)^2)`` for rows j >= m (double).

        Column m of the row-normalised factor (:meth:`_column_factor`) without its column
        scale s_m, which :meth:`_double_series` folds into the coefficients: one exponential
        per element, the row scale entering its exponent (floored at ``_EXPONENT_FLOOR``).

        Args:
            m: the column (0-based).
            rows: rows of the column, counted from row m (default: all, N - m).
            n_lines: the first lines l only (default: all N_f).
            out: a work buffer of the result's shape, written and returned.
        """
        n_lines = self.n_frequencies if n_lines is None else n_lines
        rows = slice(0, self.n_points - m) if rows is None else rows
        x = self._x_sorted[m:][rows]
        n = self.frequencies_hz[m, :n_lines]
        a = self._config.coherence_decay * n / self._config.mean_speed_mps
        if out is None:
            out = np.empty((x.size, n_lines))
        np.multiply.outer(x - self._x_sorted[m], a, out=out)
        np.subtract(self._log_row_scale[m:][rows, :n_lines], out, out=out)
        np.maximum(out, _EXPONENT_FLOOR, out=out)
        return np.exp(out, out=out)

    def _column_factor(self, m: int) -> FloatArray:
        """:meth:`_unit_column` with the row normalisation of the module docstring."""
        return self._unit_column(m) * self._row_scale[m:]

    def _markov(self, table: NDArray[np.complex128]) -> None:
        """Replace ``B_l`` by ``L(n_l) B_l`` for every line l, in place (single indexing).

        The Markov recursion of the module docstring over the sorted points, vectorised
        over the frequencies; equal gaps share their rho and sqrt(1 - rho^2).

        Args:
            table: shape (N, N_f), row m the m-th point sorted by x (any strides).
        """
        a = self._config.coherence_decay * self.frequencies_hz / self._config.mean_speed_mps
        factors: dict[float, tuple[FloatArray, FloatArray]] = {}
        gaps = np.diff(self._x_sorted)
        for j in range(1, self.n_points):
            gap = float(gaps[j - 1])
            if gap not in factors:
                decay = a * gap
                factors[gap] = (np.exp(-decay), np.sqrt(-np.expm1(-2.0 * decay)))
            rho, scale = factors[gap]
            for part in (table.real, table.imag):
                part[j] *= scale
                part[j] += rho * part[j - 1]

    def _single_table(self, name: Component) -> FloatArray:
        """One base period of the single-indexed field, shape (N, M), sorted rows, m/s.

        ``sum_l Re(Y_jl exp(i 2 pi l q / M))`` for l = 1 .. N_f as one real inverse FFT
        per point: irfft with ``norm="forward"`` (no 1/M) sums ``2 Re(X_l e^...)`` over the
        interior bins and ``X_(M/2) (-1)^q`` at Nyquist, so X_l = Y_l / 2 inside and
        X_(M/2) = Re Y at Nyquist (when N_f = M / 2). Built on first use and kept.
        """
        if name not in self._series:
            power, phase = self._draws[name]
            m_len, n_f = self.sample_count, self.n_frequencies
            half = np.zeros((self.n_points, m_len // 2 + 1), dtype=complex)
            body = half[:, 1 : n_f + 1]
            # X = B / 2 = (sqrt(2 P) / 2) exp(i phi), written into the half spectrum.
            amplitude = 0.5 * np.sqrt(2.0 * power)
            np.cos(phase, out=body.real)
            np.sin(phase, out=body.imag)
            body.real *= amplitude
            body.imag *= amplitude
            self._markov(body)
            if 2 * n_f == m_len:
                half[:, n_f] = 2.0 * half[:, n_f].real
            self._series[name] = scipy.fft.irfft(half, n=m_len, axis=1, norm="forward")
        return self._series[name]

    def component(self, name: Component, start_index: int, n_samples: int) -> FloatArray:
        """Samples ``start_index ... start_index + n_samples - 1`` of one component by FFT.

        Returns:
            Shape (n_samples, N) in the order of the stations given, m/s; sample p is at
            ``t = p * dt_s``.
        """
        self._check_component(name)
        if n_samples < 0:
            raise WindInputError(f"n_samples = {n_samples!r} must be >= 0")
        if self.frequency_indexing == "single":
            m_len = self.sample_count
            p = start_index + np.arange(n_samples, dtype=np.int64)
            first = start_index % m_len
            # Within one base period the table is read as a slice, else gathered mod M.
            window: slice | NDArray[np.int64] = (
                slice(first, first + n_samples) if first + n_samples <= m_len else np.mod(p, m_len)
            )
            period = self._single_table(name)
            # Rows back to the order given, in the same gather as the time window.
            if isinstance(window, slice):
                return period[self._rank, window].T
            return period[self._rank[:, None], window[None, :]].T
        out = self._double_blocks((name,), start_index, n_samples)[0]
        unsorted = np.empty_like(out)
        unsorted[self._order] = out
        return unsorted.T

    def _double_blocks(
        self, names: tuple[Component, ...], start_index: int, n_samples: int
    ) -> FloatArray:
        """:meth:`_double_series` over the aligned blocks of ``_BLOCK_SAMPLES`` that cover
        the samples asked for, cut to them: shape (len(names), N, n_samples)."""
        if n_samples == 0:
            return np.zeros((len(names), self.n_points, 0))
        size = _BLOCK_SAMPLES
        first_block = start_index // size
        last_block = (start_index + n_samples - 1) // size
        starts = [block * size for block in range(first_block, last_block + 1)]
        joined = self._double_series(names, starts, size)
        offset = start_index - first_block * size
        return joined[:, :, offset : offset + n_samples]

    def _double_series(
        self, names: tuple[Component, ...], starts: Sequence[int], n_samples: int
    ) -> FloatArray:
        """Blocks of ``n_samples`` samples from each of ``starts``, of the double comb's
        components ``names``, joined in time.

        The components share the frequencies and hence the factor: each column m's
        row-normalised factor is built once (:meth:`_scaled_exponential`), its column scale
        s_m folded into every component's coefficients. Each row's sum over l,
        ``z_q = sum_l c_l exp(i 2 pi l q / M)``, is needed at a block's samples only, and
        the factor of row j >= m decays with frequency the faster the farther x_j lies from
        x_m, to below ``exp(_TRUNCATION_EXPONENT)`` after some L_j lines. Rows whose
        L_j + K - 1 (K = ``n_samples``) is small enough are summed by the chirp-z transform
        (Bluestein: ``l k = (l^2 + k^2 - (k - l)^2) / 2`` turns the K sums into one
        convolution, two FFTs of a length P >= L_j + K - 1); the others, of all the
        components, go through one inverse FFT of length M (``norm="forward"``: the plain
        sum), read at the blocks' samples. Which rows take which sum depends on K alone,
        so every block is summed the same way wherever it starts; what does not depend on
        the start (the factors, the FFTs of length M, the chirp kernels) is computed once
        for all the blocks. The chirp-z sums of a few rows each are batched across the
        columns by FFT length.

        Args:
            names: the components.
            starts: the blocks' first sample indices (one at least).
            n_samples: samples per block (>= 1).

        Returns:
            Shape (len(names), N, len(starts) * n_samples), rows sorted by x, m/s.
        """
        n_s, m_len, n_f = self.n_points, self.sample_count, self.n_frequencies
        tables = [self._coefficient_table(name) for name in names]
        count = len(tables)
        full = n_s * m_len
        steps = np.arange(n_samples, dtype=np.int64)
        # Per block: its samples p, where they sit in the FFT output of length M (a slice
        # within one base period, else gathered mod M), and its place in the result.
        blocks = []
        for b, start in enumerate(starts):
            p = start + steps
            first = start % m_len
            window: slice | NDArray[np.int64] = (
                slice(first, first + n_samples) if first + n_samples <= m_len else np.mod(p, m_len)
            )
            blocks.append((p, first, window, slice(b * n_samples, (b + 1) * n_samples)))
        # Chirp-z: rows up to this many lines beat the FFT of length M (two FFTs of P).
        fft_cost = m_len * math.log2(m_len)
        chirp_size = _chirp_size_limit(fft_cost, _CHIRP_COST_RATIO)
        chirp_lines = chirp_size - n_samples + 1
        # The chirps exp(i pi (l^2 + 2 l q_0) / M) (per block start q_0) and exp(i pi k^2 /
        # M), integers mod 2M.
        lines = np.arange(min(max(chirp_lines, 0), n_f), dtype=np.int64)
        chirp_out = np.exp((1j * np.pi / m_len) * np.mod(steps * steps, 2 * m_len))
        out = np.zeros((count, n_s, len(starts) * n_samples))
        # The lines l >= N_f stay zero; the FFT writes into its own buffer.
        spectra = np.zeros((count * n_s, m_len), dtype=np.complex128)
        series = np.empty_like(spectra)
        work = np.empty(n_s * n_f)
        scales = np.empty((n_s, n_f))
        # Column m's phase exp(i 2 pi (m + 1) p / (N_s M)) at each block's samples.
        rotations = np.empty((len(starts), n_s, n_samples), dtype=np.complex128)
        # Chirp-z batches of rows (column m, rows begin:end of it, lines), by FFT length.
        batches: dict[int, list[tuple[int, int, int, int]]] = {}
        for m in range(n_s):
            rows = n_s - m
            scales[m] = self._decay_and_scale(m)[1]
            for b, (p, _, _, _) in enumerate(blocks):
                angle = (2.0 * np.pi / full) * np.mod((m + 1) * p, full)
                np.cos(angle, out=rotations[b, m].real)
                np.sin(angle, out=rotations[b, m].imag)
            # Row j's factor exp(log r_j - a_ml (x_j - x_m)) (r_j: the row scale) stays
            # below the truncation beyond its first needed[j] lines.
            needed = self._needed_lines(m, self._log_row_scale_max[m:])
            wide = np.flatnonzero(needed > chirp_lines)
            split = int(wide[-1]) + 1 if wide.size else 0
            for begin in range(split, rows, _CHIRP_ROWS):
                end = min(begin + _CHIRP_ROWS, rows)
                width = int(needed[begin:end].max())
                if width:  # else nothing above the truncation
                    length = scipy.fft.next_fast_len(width + n_samples - 1)
                    batches.setdefault(length, []).append((m, begin, end, width))
            if not split:
                continue
            factor = self._scaled_exponential(
                m, slice(0, split), out=work[: split * n_f].reshape(split, n_f)
            )
            spectrum_rows = spectra[: count * split]
            for c, table in enumerate(tables):
                np.multiply(
                    factor,
                    (scales[m] * table[m])[None, :],
                    out=spectrum_rows[c * split : (c + 1) * split, :n_f],
                )
            values = np.fft.ifft(
                spectrum_rows, axis=1, norm="forward", out=series[: count * split]
            )
            for b, (_, _, window, place) in enumerate(blocks):
                picked = values[:, window].reshape(count, split, n_samples)
                out[:, m : m + split, place] += (picked * rotations[b, m]).real
        # The chirp-z rows, batched across the columns by FFT length.
        chirps_in = [
            np.exp((1j * np.pi / m_len) * np.mod(lines * (lines + 2 * first), 2 * m_len))
            for _, first, _, _ in blocks
        ]
        capacity = count * _CHIRP_ROWS * _CHIRP_BATCH
        padded = np.empty(capacity * scipy.fft.next_fast_len(chirp_size), dtype=np.complex128)
        transform = np.empty_like(padded)
        for length, tasks in batches.items():
            kernel = _chirp_kernel(m_len, n_samples, length)
            for group in range(0, len(tasks), _CHIRP_BATCH):
                chosen = tasks[group : group + _CHIRP_BATCH]
                n_rows = count * sum(end - begin for _, begin, end, _ in chosen)
                data = padded[: n_rows * length].reshape(n_rows, length)
                # The factors (in the work buffer), the same for every block.
                factors = []
                used = 0
                for m, begin, end, width in chosen:
                    size = end - begin
                    buffer = work[used : used + size * width].reshape(size, width)
                    factors.append(self._scaled_exponential(m, slice(begin, end), width, buffer))
                    used += size * width
                for b, (_, _, _, place) in enumerate(blocks):
                    chirp_in = chirps_in[b]
                    data[:] = 0.0
                    base = 0
                    for (m, begin, end, width), factor in zip(chosen, factors, strict=True):
                        size = end - begin
                        for c, table in enumerate(tables):
                            weight = scales[m, :width] * table[m, :width] * chirp_in[:width]
                            row = base + c * size
                            np.multiply(
                                factor, weight[None, :], out=data[row : row + size, :width]
                            )
                        base += count * size
                    transformed = np.fft.fft(
                        data, axis=1, out=transform[: n_rows * length].reshape(data.shape)
                    )
                    transformed *= kernel[None, :]
                    np.fft.ifft(transformed, axis=1, norm="forward", out=data)
                    base = 0
                    for m, begin, end, _ in chosen:
                        size = end - begin
                        picked = data[base : base + count * size, :n_samples]
                        phase = chirp_out * rotations[b, m]
                        out[:, m + begin : m + end, place] += (
                            picked.reshape(count, size, n_samples) * phase
                        ).real
                        base += count * size
        return out

    def direct_sum(self, name: Component, t_s: ArrayLike) -> FloatArray:
        """The double sum of eq. 8 evaluated term by term (reference; slow), shape (K, N).

        Over the columns m of the closed-form factor and the lines l of either comb, with
        the uncorrelated coefficients ``B_ml`` (not the FFT's tables or, for the single
        comb, its Markov recursion).
        """
        coefficients = self._coefficient_table(name)
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        n_s = self.n_points
        single = self.frequency_indexing == "single"
        out = np.zeros((n_s, t.size))
        for m in range(n_s):
            lines = self.frequencies_hz if single else self.frequencies_hz[m]
            angle = 2.0 * np.pi * np.outer(lines, t)
            waves = np.abs(coefficients[m])[:, None] * np.cos(
                angle + np.angle(coefficients[m])[:, None]
            )
            factor = self._unit_column(m, lines) if single else self._column_factor(m)
            out[m:] += factor @ waves
        unsorted = np.empty_like(out)
        unsorted[self._order] = out
        return unsorted.T

    def _check_component(self, name: Component) -> None:
        if name not in self.components:
            raise WindInputError(
                f"component {name!r} is not simulated (components: {list(self.components)})"
            )

    def _coefficient_table(self, name: Component) -> NDArray[np.complex128]:
        """The uncorrelated ``B_ml = sqrt(2 P_l) exp(i phi_ml)``, shape (N, N_f)."""
        self._check_component(name)
        if name not in self._coefficients:  # single indexing: built on first use
            power, phase = self._draws[name]
            self._coefficients[name] = np.sqrt(2.0 * power)[None, :] * np.exp(1j * phase)
        return self._coefficients[name]

    def generate(self, t0_s: float, duration_s: float) -> SampledWindField:
        """The field on ``t = t0_s + k dt_s``, ``0 <= k < round(duration_s / dt_s)``.

        ``t0_s`` must be a multiple of ``dt_s`` (to 1e-6 of a step), so that successive
        chunks join seamlessly; ask for one extra step to hold both ends of a span. The
        stations are returned sorted by x; v is zero unless ``along_deck_gust``.
        """
        start = round(t0_s / self.dt_s)
        if abs(start * self.dt_s - t0_s) > 1e-6 * self.dt_s:
            raise WindInputError(f"t0_s = {t0_s!r} s is not a multiple of dt = {self.dt_s} s")
        count = round(duration_s / self.dt_s)
        if count < 1:
            raise WindInputError(f"duration_s = {duration_s!r} s holds no time step")
        if np.any(np.diff(self._x_sorted) <= 0.0):
            raise WindInputError("a sampled field needs distinct stations")
        if self.frequency_indexing == "single":
            values = {
                name: self.component(name, start, count)[:, self._order]
                for name in self.components
            }
        else:
            # All components in one pass over the columns, rows already sorted by x.
            series = self._double_blocks(self.components, start, count)
            values = {
                name: np.ascontiguousarray(series[c].T) for c, name in enumerate(self.components)
            }
        zeros = np.zeros((count, self.n_points))
        return SampledWindField(
            t_s=(start + np.arange(count, dtype=np.float64)) * self.dt_s,
            x_m=self._x_sorted.copy(),
            u_mps=values["u"],
            v_mps=values.get("v", zeros),
            w_mps=values["w"],
            mean_speed_mps=self._config.mean_speed_mps,
            direction_sign=self._config.direction_sign,
            height_m=self._config.height_m,
        )
