"""Linear interpolation of a road profile's tracks on their uniform station grid
(``sim_core.road.roughness.RoadProfile.sample``'s equations).

A point at station x on track s takes ``e[s, i] (1 - f) + e[s, i + 1] f`` of the elevation
table e (and the same of the slope table), with ``p = clip((x - x0) / dx, 0, n - 1)``,
``i = min(floor(p), n - 2)`` and ``f = p - i``: the operations, and their order, of the numpy
expression they replace, so the kernel gives its numbers bit for bit.
"""

from __future__ import annotations

from typing import Any

from sim_core.kernels._jit import kernel


@kernel
def track_lerp(
    x0: float,
    dx: float,
    elevation: Any,
    slope: Any,
    x: Any,
    side: Any,
    out_elevation: Any,
    out_slope: Any,
) -> None:
    """Elevation and slope (P,) of points at stations x (P,) on tracks ``side`` (P,), from
    the tables (2, n) on the grid ``x0 + dx j``."""
    n = elevation.shape[1]
    top = n - 1.0
    for p in range(x.size):
        position = min(max((x[p] - x0) / dx, 0.0), top)
        i = min(int(position), n - 2)
        f = position - i
        s = side[p]
        out_elevation[p] = elevation[s, i] * (1.0 - f) + elevation[s, i + 1] * f
        out_slope[p] = slope[s, i] * (1.0 - f) + slope[s, i + 1] * f
