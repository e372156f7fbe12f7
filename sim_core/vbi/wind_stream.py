"""A wind field that arrives one time sample at a time (the simulator node's ``/wind/field``).

The ROS wind node publishes the rows of :class:`~sim_core.wind.field.SampledWindField`
(fluctuations at the field stations, sample ``k`` at ``t = k dt``) ahead of ``/clock``.
:class:`WindStream` keeps the rows that the solver still needs and answers the same
``sample(t, x)`` and ``velocity_map(t, x)`` queries as a pre-generated field, with the same
bilinear interpolation on the same grid values, so that a live run reproduces the offline
run bit for bit (a test checks this).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sim_core.vbi.errors import VbiError
from sim_core.wind.field import SampledWindField, WindSample

FloatArray = NDArray[np.float64]


class WindStreamError(VbiError):
    """A wind sample arrived out of order, on another grid, or is missing."""


class WindStream:
    """Rows of a sampled wind field by time index, appended as they arrive.

    Args:
        x_m: field stations along the deck (map x), strictly increasing (N,), m.
        dt_s: time step of the field, s (row ``k`` is at ``t = k * dt_s``).
        mean_speed_mps: V0, m/s.
        direction_sign: the mean wind blows toward ``direction_sign * y`` of map.
        height_m: height of the stations, m.
    """

    def __init__(
        self,
        x_m: ArrayLike,
        dt_s: float,
        *,
        mean_speed_mps: float,
        direction_sign: int,
        height_m: float,
    ) -> None:
        x = np.asarray(x_m, dtype=np.float64)
        if x.ndim != 1 or x.size < 1 or np.any(np.diff(x) <= 0.0):
            raise WindStreamError("wind stations must be a strictly increasing 1D array")
        if not dt_s > 0.0:
            raise WindStreamError(f"wind time step {dt_s!r} s must be positive")
        self.x_m = x
        self.dt_s = float(dt_s)
        self.mean_speed_mps = float(mean_speed_mps)
        self.direction_sign = int(direction_sign)
        self.height_m = float(height_m)
        self._rows: dict[int, tuple[FloatArray, FloatArray, FloatArray]] = {}
        self._last_index = -1
        self._field: SampledWindField | None = None

    @property
    def last_index(self) -> int:
        """Index of the latest row held (-1 before the first)."""
        return self._last_index

    @property
    def covered_until_s(self) -> float:
        """Time of the latest row held, s (-inf before the first)."""
        return self._last_index * self.dt_s if self._last_index >= 0 else -math.inf

    def index_of(self, t_s: float) -> int:
        """Row index of a time on the grid (to 1e-6 of a step).

        Raises:
            WindStreamError: if ``t_s`` is off the grid.
        """
        k = round(t_s / self.dt_s)
        if abs(k * self.dt_s - t_s) > 1e-6 * self.dt_s:
            raise WindStreamError(f"wind sample at t = {t_s!r} s is off the {self.dt_s} s grid")
        return k

    def add(self, index: int, u_mps: ArrayLike, v_mps: ArrayLike, w_mps: ArrayLike) -> bool:
        """Append row ``index``; returns False for a row already held (a repeat).

        Raises:
            WindStreamError: if a row is skipped or has the wrong size.
        """
        if index <= self._last_index:
            return False
        if self._last_index >= 0 and index != self._last_index + 1:
            raise WindStreamError(
                f"wind sample {index} (t = {index * self.dt_s:.6g} s) follows sample "
                f"{self._last_index}: {index - self._last_index - 1} missing"
            )
        row = tuple(np.asarray(a, dtype=np.float64).reshape(-1) for a in (u_mps, v_mps, w_mps))
        if any(r.size != self.x_m.size for r in row):
            raise WindStreamError(
                f"wind sample {index} has {[r.size for r in row]} values, expected "
                f"{self.x_m.size} per component"
            )
        self._rows[index] = row  # type: ignore[assignment]
        self._last_index = index
        self._field = None
        return True

    def discard_before(self, t_s: float) -> None:
        """Drop rows that no query at or after ``t_s`` can use (keeps one row before it)."""
        keep_from = math.floor(t_s / self.dt_s + 1e-9) - 1
        stale = [k for k in self._rows if k < keep_from]
        for k in stale:
            del self._rows[k]
        if stale:
            self._field = None

    def _current(self) -> SampledWindField:
        if self._field is None:
            if not self._rows:
                raise WindStreamError("no wind sample has arrived yet")
            keys = sorted(self._rows)
            self._field = SampledWindField(
                t_s=np.array(keys, dtype=np.float64) * self.dt_s,
                x_m=self.x_m,
                u_mps=np.array([self._rows[k][0] for k in keys]),
                v_mps=np.array([self._rows[k][1] for k in keys]),
                w_mps=np.array([self._rows[k][2] for k in keys]),
                mean_speed_mps=self.mean_speed_mps,
                direction_sign=self.direction_sign,
                height_m=self.height_m,
            )
        return self._field

    def sample(self, t_s: ArrayLike, x_m: ArrayLike) -> WindSample:
        """Gusts by bilinear interpolation, as :meth:`SampledWindField.sample`."""
        return self._current().sample(t_s, x_m)

    def sample_grid(
        self, t_s: ArrayLike, x_m: ArrayLike, components: tuple[str, ...] = ("u", "v", "w")
    ) -> FloatArray:
        """Gusts at every time and station, as :meth:`SampledWindField.sample_grid`."""
        return self._current().sample_grid(t_s, x_m, components)

    def velocity_map(self, t_s: ArrayLike, x_m: ArrayLike) -> FloatArray:
        """Total wind velocity in map axes, as :meth:`SampledWindField.velocity_map`."""
        return self._current().velocity_map(t_s, x_m)
