"""IMU samples by their stamps onto a uniform grid, for spectral estimation.

A real IMU stream arrives at irregular stamps (the driver's latency jitter) with gaps (lost
samples; :mod:`sim_core.sensors.clock`). The spectra of :mod:`sim_core.identify` need a
uniform grid; :func:`uniform_grid` makes one from the stamps alone:

* the grid's rate is the stream's nominal rate: its measured rate rounded to a whole hertz
  (every output rate of the grades here is one; the period is the least-squares slope of
  the stamps on the samples' indices, which count a gap's lost samples as the difference
  over the median spacing, rounded: a jittered difference now and then miscounts by one,
  which moves the measured rate by up to about 0.1 Hz at 200 Hz), so that every pass of a
  run, and the runs of one IMU, land on one grid (periodograms of several passes can only
  be averaged on one frequency grid); the stamps' drift of tens of ppm is far below that
  rounding, so the frequency axis is the car computer's clock's (a drift d
  scales the frequencies found by 1 + d);
* the grid starts at the first stamp and runs while it stays within the last; each column
  is interpolated linearly in time between the samples around each grid point;
* gaps are bridged by that same linear interpolation, not split: the estimator's gaps are
  about 0.1 s, against periods of 0.5-3 s for the bridge modes it looks for, and a split
  record would cut the few Welch segments of one crossing (60 s) further. A gap bridged
  adds a straight segment where the record had noise and response: a broadband error of
  the order of (gap / record) of the signal's power.

A stream whose stamps are already uniform (integer nanoseconds all equal apart: ideal
realism) is returned unchanged, so that its estimates are those of the samples themselves,
bit for bit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

NS_PER_S = 1_000_000_000


def uniform_grid(
    t_ns: NDArray[np.int64], *columns: NDArray[np.float64]
) -> tuple[NDArray[np.int64], float, list[NDArray[np.float64]]]:
    """The grid's stamps (M,) ns, its rate (Hz) and the columns interpolated onto it.

    Args:
        t_ns: increasing stamps (N,), N >= 2.
        columns: arrays (N,) or (N, c) sampled at ``t_ns``.
    """
    t = np.asarray(t_ns, dtype=np.int64)
    steps = np.diff(t)
    spacing_ns = float(np.median(steps))
    if np.all(steps == steps[0]):
        return t, 1.0 / (spacing_ns / NS_PER_S), list(columns)
    # each sample's index: the periods between neighbours (1, or a gap's length + 1), then
    # the period as the least-squares slope of the stamps on the indices
    index = np.concatenate([[0], np.cumsum(np.maximum(1, np.round(steps / spacing_ns)))])
    period_ns = float(np.polyfit(index, (t - t[0]).astype(np.float64), 1)[0])
    rate_hz = float(round(NS_PER_S / period_ns))
    spacing_ns = NS_PER_S / rate_hz
    count = int(np.floor((t[-1] - t[0]) / spacing_ns)) + 1
    offsets = np.arange(count, dtype=np.float64) * spacing_ns
    grid = t[0] + np.round(offsets).astype(np.int64)
    at = (t - t[0]).astype(np.float64)
    out = []
    for column in columns:
        values = np.asarray(column, dtype=np.float64)
        if values.ndim == 1:
            out.append(np.interp(offsets, at, values))
        else:
            out.append(
                np.column_stack(
                    [np.interp(offsets, at, values[:, k]) for k in range(values.shape[1])]
                )
            )
    return grid, rate_hz, out


#: A spacing of received stamps above this many nominal periods is a gap: one lost sample
#: doubles a spacing, and a jitter of 0.1 period rms (0.5 ms at 200 Hz) moves it past 1.75
#: periods about once in 1e7 spacings (5.3 sigma of a difference of two jitters).
GAP_PERIODS = 1.75


def gap_mask(
    t_ns: NDArray[np.int64], grid_ns: NDArray[np.int64], rate_hz: float
) -> NDArray[np.bool_]:
    """Grid points (M,) that fall inside a gap of the stamps ``t_ns`` (N,): between two
    received samples more than :data:`GAP_PERIODS` nominal periods (``1 / rate_hz``) apart,
    where :func:`uniform_grid` bridged the record by a straight line."""
    t = np.asarray(t_ns, dtype=np.int64)
    grid = np.asarray(grid_ns, dtype=np.int64)
    steps = np.diff(t)
    wide = steps > GAP_PERIODS * NS_PER_S / rate_hz
    if not np.any(wide):
        return np.zeros(grid.size, dtype=bool)
    # the step each grid point lies in (a point on a stamp belongs to the step after it)
    step = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, steps.size - 1)
    return np.asarray(wide[step] & (grid > t[step]), dtype=bool)
