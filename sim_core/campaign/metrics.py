"""The metrics of one estimate against the bridge model's modes, and their spread over runs:
one definition for ``vbi campaign``'s report, ``vbi score`` and the estimator benchmark.

For a mode of frequency ``f_m`` and an estimate's peaks (confirmed and tentative):

* error: ``|f - f_m| / f_m`` of the peak nearest the mode, whatever its status
  (:func:`mode_error`; infinite without peaks), the campaign's ``errors`` and
  :mod:`sim_core.campaign.scoring`'s ``relative_errors``;
* detected: a *confirmed* peak within ``hit_fraction * f_m`` of the mode (:func:`detected`);
* false confirmation: a confirmed peak with no mode of the channel's kind within
  ``hit_fraction`` of the peak's own frequency (:func:`false_confirmations`).

Spreads over runs (:func:`band`): the median and the 10th and 90th percentiles (linear
interpolation), an infinite error (no peak) counted as larger than any: a percentile that
falls on one, or between one and a finite error, is infinite, so a median is infinite when
half the runs or more found nothing.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray


def mode_error(peaks_hz: Sequence[float], mode_hz: float) -> float:
    """``|f - f_mode| / f_mode`` of the peak nearest ``mode_hz`` (any status); inf without
    peaks."""
    found = np.asarray(peaks_hz, dtype=np.float64)
    if found.size == 0:
        return float("inf")
    return float(np.min(np.abs(found - mode_hz)) / mode_hz)


def detected(confirmed_hz: Sequence[float], mode_hz: float, hit_fraction: float) -> bool:
    """Whether a confirmed peak lies within ``hit_fraction * mode_hz`` of the mode."""
    return any(abs(f - mode_hz) <= hit_fraction * mode_hz for f in confirmed_hz)


def false_confirmations(
    confirmed_hz: Sequence[float], kind_modes_hz: Sequence[float], hit_fraction: float
) -> list[float]:
    """The confirmed peaks (Hz) with no mode of the channel's kind within ``hit_fraction``
    of the peak's frequency (every confirmed peak when the model has no such mode)."""
    modes = np.asarray(kind_modes_hz, dtype=np.float64)
    return [
        float(f)
        for f in confirmed_hz
        if modes.size == 0 or float(np.min(np.abs(modes - f))) > hit_fraction * f
    ]


def percentile(values: NDArray[np.float64] | Sequence[float], q: float) -> float:
    """The ``q``-th percentile (linear), inf where it falls on an infinite value or between
    one and a finite one (nan for no values)."""
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return float("nan")
    finite = np.isfinite(x)
    if finite.all():
        return float(np.percentile(x, q))
    if not finite.any():
        return float("inf")
    largest = float(np.max(x[finite]))
    # numpy's interpolation meets inf - inf and 0 * inf: a stand-in above every finite value
    value = float(np.percentile(np.where(finite, x, 2.0 * abs(largest) + 1.0), q))
    return float("inf") if value > largest else value


def band(values: NDArray[np.float64] | Sequence[float]) -> tuple[float, float, float]:
    """(median, 10th, 90th percentile) of :func:`percentile`."""
    return percentile(values, 50), percentile(values, 10), percentile(values, 90)
