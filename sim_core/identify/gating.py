"""Weights that take the IMU's gaps out of the spectra: the gate of a bridged record.

A field IMU loses samples in gaps (:mod:`sim_core.sensors.clock`: a 0.1 s gap about every
10 s at the defaults, some much longer: the lengths are geometric). The analysis grid
bridges a gap by a straight line (:func:`~sim_core.sensors.resample.uniform_grid`), which
is harmless for the deck's slow motion but not for what the estimator subtracts from it:
the car's own lateral motion (0.1-0.4 m/s^2 at 1-5 Hz) is cancelled by the contact-point
recovery only where the record holds it, so a bridged 0.45 s gap leaves a residual bump of
about 0.09 m/s^2 in the recovered deck acceleration (found on seed 6 of the KPH default;
the deck's own motion there is about 1e-3 m/s^2), whose energy equals the rest of the
crossing's. The recovery's filters also spread it by a few tens of milliseconds.

The gate ``g`` (K,) is 0 over each gap widened by ``margin_s`` on both sides, rises to 1
over ``ramp_s`` by a raised cosine, and is 1 elsewhere. Weighted by it, the wind
compensation's least squares ignores the gap
(:func:`~sim_core.identify.wind_compensation.compensate_wind`, ``weights``) and each Welch
window's periodogram is taken of the gated samples, its density scaled by the window's own
``sum (w g)^2`` (:func:`~sim_core.identify.averaging.average_psd`, ``gates``): the same
normalisation as a short window's, so the gated window estimates the same PSD. This is the
standard treatment of gapped records by a data window with zeros (Heinzel, Rüdiger &
Schilling 2002, section 9, on windows and their normalisation; the gate's own spectrum
convolves the record's, a leakage of the order of the gated fraction).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sim_core.identify.errors import SpectrumInputError

#: Each gap is widened by this on both sides, s (the recovery's filters spread the bridged
#: line's error by a few tens of milliseconds: the seed-6 bump, 0.09 m/s^2, is below 1 % of
#: its height 0.05 s outside the gap).
MARGIN_S = 0.1
#: The gate's raised-cosine edge, s.
RAMP_S = 0.1


def gap_gate(
    in_gap: NDArray[np.bool_],
    sample_rate_hz: float,
    *,
    margin_s: float = MARGIN_S,
    ramp_s: float = RAMP_S,
) -> NDArray[np.float64]:
    """The gate (K,) in [0, 1] of a record whose samples ``in_gap`` (K,) were bridged."""
    gap = np.asarray(in_gap, dtype=bool)
    if gap.ndim != 1 or not sample_rate_hz > 0.0 or margin_s < 0.0 or ramp_s < 0.0:
        raise SpectrumInputError(
            f"gap_gate needs a 1-D mask and a positive rate (got {gap.shape}, "
            f"{sample_rate_hz!r} Hz, margin {margin_s!r} s, ramp {ramp_s!r} s)"
        )
    n = gap.size
    if not np.any(gap):
        return np.ones(n)
    # distance (samples) of each sample from the nearest gap sample, both directions
    index = np.arange(n)
    last = np.where(gap, index, -n - 1)
    np.maximum.accumulate(last, out=last)
    following = np.where(gap, index, 2 * n + 1)
    following = np.minimum.accumulate(following[::-1])[::-1]
    distance_s = np.minimum(index - last, following - index) / sample_rate_hz
    ramp = (
        np.clip((distance_s - margin_s) / ramp_s, 0.0, 1.0)
        if ramp_s > 0.0
        else ((distance_s > margin_s).astype(np.float64))
    )
    return np.asarray(0.5 - 0.5 * np.cos(np.pi * ramp), dtype=np.float64)
