"""ISO 8608 random road profiles for the two wheel tracks of a lane.

Spectrum (ISO 8608:2016): displacement PSD per cycle/m, one-sided,
``Gd(n) = Gd(n0) (n / n0)^-w``, ``n0 = 0.1`` cycles/m, for ``n_min <= n <= n_max``.

Synthesis: the spectral representation (Shinozuka & Deodatis 1991) on a uniform wavenumber
grid ``n_k = k / L_p`` of a periodic profile of length ``L_p``,
``h(x) = sum_k A_k cos(2 pi n_k x + psi_k)``, ``A_k = sqrt(2 Gd(n_k) dn)``, with phases
uniform on [0, 2 pi) from the seeded generator, evaluated by one inverse real FFT.

Two wheel tracks a distance ``B`` apart: for an isotropic surface with ``w = 2`` the
normalised cross-spectrum of parallel tracks is real,
``rho(n) = kappa B K1(kappa B)``, ``kappa = 2 pi n`` (Dodds & Robson 1973, J. Sound Vib.
31(2); Kamash & Robson 1978): integrating the 2-D spectrum ``S(k) ~ |k|^-3`` across the
transverse wavenumber gives ``2/kappa^2`` for one track and ``2 (B/kappa) K1(kappa B)`` for
the cross term. The right track is built as ``rho * left + sqrt(1 - rho^2) * independent``,
which has the same PSD and this cross-spectrum. For ``w != 2`` the same ``rho`` is used as
an approximation. ``track_model = "identical"`` uses one profile for both tracks instead
(no roll excitation from the road).

Tyre patch: the tyre envelops short waves; it is modelled as a moving average over the
contact patch length ``l`` (a common first-order envelope model, e.g. Sun 2001; ISO 8608
notes that the wheel filters wavelengths shorter than its patch), i.e. each component is
multiplied by ``sinc(n l) = sin(pi n l) / (pi n l)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

from sim_core.kernels import road as road_kernels
from sim_core.road.config import RoadConfig
from sim_core.road.errors import RoadError

N0_CPM = 0.1


def track_cross_spectrum_ratio(n_cpm: ArrayLike, track_width_m: float) -> NDArray[np.float64]:
    """Normalised cross-spectrum ``rho(n) = kappa B K1(kappa B)`` of two parallel tracks.

    Args:
        n_cpm: spatial frequencies in cycles/m, any shape, >= 0.
        track_width_m: distance B between the tracks in m.

    Returns:
        rho in [0, 1], same shape; 1 at n = 0.
    """
    z = 2.0 * np.pi * np.asarray(n_cpm, dtype=np.float64) * track_width_m
    out = np.ones_like(z)
    positive = z > 0.0
    out[positive] = z[positive] * special.k1(z[positive])
    return out


@dataclass(frozen=True)
class RoadProfile:
    """Tabulated elevation of the two wheel tracks of one lane.

    Attributes:
        x_m: stations along the deck axis, uniform, shape (n,).
        elevation_m: elevation of the (left, right) track, shape (2, n), already filtered
            by the tyre patch.
        slope: d elevation / dx of each track, shape (2, n) (dimensionless).
    """

    x_m: NDArray[np.float64]
    elevation_m: NDArray[np.float64]
    slope: NDArray[np.float64]

    @classmethod
    def smooth(cls, x_min_m: float, x_max_m: float) -> RoadProfile:
        """A perfectly smooth road over [x_min_m, x_max_m]."""
        x = np.array([x_min_m, x_max_m], dtype=np.float64)
        zeros = np.zeros((2, 2))
        return cls(x, zeros, zeros.copy())

    @classmethod
    def generate(
        cls,
        config: RoadConfig,
        *,
        x_min_m: float,
        x_max_m: float,
        track_width_m: float,
        rng: np.random.Generator,
    ) -> RoadProfile:
        """Draw a profile over [x_min_m, x_max_m] for tracks ``track_width_m`` apart.

        Args:
            config: class, band, waviness, tyre patch and track model.
            x_min_m, x_max_m: extent along the deck axis in m (x_min < x_max).
            track_width_m: distance between the left and right wheel tracks in m (> 0).
            rng: seeded generator; two arrays of phases are drawn from it.
        """
        if not x_max_m > x_min_m:
            raise RoadError(f"road extent [{x_min_m}, {x_max_m}] m is empty")
        if not track_width_m > 0.0:
            raise RoadError(f"track_width_m = {track_width_m!r} must be > 0")
        if not config.enabled:
            return cls.smooth(x_min_m, x_max_m)
        dx = config.sample_step_m
        # The periodic synthesis length must exceed the extent and the longest wave.
        span = max(x_max_m - x_min_m, 1.0 / config.n_min_cpm)
        n_samples = 1 << int(np.ceil(np.log2(span / dx + 1.0)))
        n = np.fft.rfftfreq(n_samples, d=dx)
        dn = 1.0 / (n_samples * dx)
        band = (n >= config.n_min_cpm) & (n <= config.n_max_cpm)
        gd = np.zeros_like(n)
        gd[band] = config.gd_n0_m3 * (n[band] / N0_CPM) ** (-config.waviness)
        amplitude = np.sqrt(2.0 * gd * dn) * np.sinc(n * config.tyre_patch_length_m)
        phase_left = rng.uniform(0.0, 2.0 * np.pi, n.size)
        phase_other = rng.uniform(0.0, 2.0 * np.pi, n.size)
        left = amplitude * np.exp(1j * phase_left)
        if config.track_model == "identical":
            right = left
        else:
            rho = track_cross_spectrum_ratio(n, track_width_m)
            right = rho * left + np.sqrt(1.0 - rho**2) * amplitude * np.exp(1j * phase_other)
        # irfft(c) * N = sum_k c_k e^{i 2 pi k j / N} (+ conj): Re part gives the cosine sum.
        tracks = np.fft.irfft(np.vstack([left, right]), n=n_samples, axis=1) * (n_samples / 2.0)
        count = int(np.ceil((x_max_m - x_min_m) / dx)) + 1
        x = x_min_m + dx * np.arange(count)
        elevation = tracks[:, :count]
        slope = np.asarray(np.gradient(elevation, dx, axis=1), dtype=np.float64)
        return cls(np.asarray(x, dtype=np.float64), elevation, slope)

    def sample(
        self, x_m: ArrayLike, track: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Elevation and slope of ``track`` (0 = left, 1 = right) at stations ``x_m``.

        Linear interpolation in the table; shapes follow ``x_m`` (broadcast with track).

        Raises:
            RoadError: if a station is outside the tabulated extent.
        """
        x = np.asarray(x_m, dtype=np.float64)
        side = np.asarray(track, dtype=np.intp)
        x, side = np.broadcast_arrays(x, side)
        lo, hi = self.x_m[0], self.x_m[-1]
        if x.size and (x.min() < lo - 1e-9 or x.max() > hi + 1e-9):
            raise RoadError(
                f"road profile asked at x in [{x.min():.3f}, {x.max():.3f}] m, "
                f"outside its extent [{lo:.3f}, {hi:.3f}] m"
            )
        step = (hi - lo) / (self.x_m.size - 1)
        elev = np.empty(x.shape)
        slope = np.empty(x.shape)
        road_kernels.track_lerp(
            float(lo),
            float(step),
            self.elevation_m,
            self.slope,
            np.ascontiguousarray(x, dtype=np.float64).ravel(),
            np.ascontiguousarray(side, dtype=np.intp).ravel(),
            elev.reshape(-1),
            slope.reshape(-1),
        )
        return elev, slope
