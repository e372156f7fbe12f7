"""Bilinear sampling of a gust field tabulated on a (time, station) grid
(``sim_core.wind.field.SampledWindField.sample``'s equations).

A value at (t, x) is ``(1 - a)(1 - b) F[i, j] + (1 - a) b F[i, j + 1] + a (1 - b)
F[i + 1, j] + a b F[i + 1, j + 1]`` with ``t_i <= t < t_{i+1}``, ``a = (t - t_i) /
(t_{i+1} - t_i)`` and the same in x; a point outside a grid takes its end (clamped), and a
grid of one sample has weight 0. The products and sums are taken in that order, as numpy
evaluates the expression, so the kernel gives numpy's numbers bit for bit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim_core.kernels._jit import helper, kernel
from sim_core.kernels.wind import interp_at


@helper
def bracket(grid: Any, value: float) -> tuple[int, float]:
    """Left index i and weight a of ``value`` on ``grid`` (clamped to its ends):
    ``numpy.searchsorted(grid, v, side="right") - 1`` limited to [0, n - 2], found by
    :func:`~sim_core.kernels.wind.interp_at` on the strictly increasing grid."""
    n = grid.size
    if n == 1:
        return 0, 0.0
    clipped = min(max(value, grid[0]), grid[n - 1])
    index = min(max(interp_at(clipped, grid), 0), n - 2)
    return index, (clipped - grid[index]) / (grid[index + 1] - grid[index])


@helper
def corner_weights(a: float, b: float) -> tuple[float, float, float, float]:
    """The weights of F[i, j], F[i, j + 1], F[i + 1, j], F[i + 1, j + 1] (module docstring)."""
    return (1.0 - a) * (1.0 - b), (1.0 - a) * b, a * (1.0 - b), a * b


@helper
def blend(f: Any, i: int, j: int, w: tuple[float, float, float, float]) -> float:
    """The weighted sum of the cell's corners of f (T, X), in the module docstring's order."""
    left = w[0] * f[i, j] + w[1] * f[i, j + 1]
    return left + w[2] * f[i + 1, j] + w[3] * f[i + 1, j + 1]  # type: ignore[no-any-return]


@kernel
def bilinear(t_grid: Any, x_grid: Any, stack: Any, t: Any, x: Any, out: Any) -> None:
    """``out[c, p]`` (C, P): component c of ``stack`` (C, T, X) at the points (t[p], x[p])."""
    for p in range(t.size):
        i, a = bracket(t_grid, t[p])
        j, b = bracket(x_grid, x[p])
        w = corner_weights(a, b)
        for c in range(stack.shape[0]):
            out[c, p] = blend(stack[c], i, j, w)


@kernel
def bilinear_grid(
    t_grid: Any, x_grid: Any, stack: Any, components: Any, t: Any, x: Any, out: Any
) -> None:
    """``out[k, b, p]`` (K, B, P): component ``components[k]`` of ``stack`` at every time
    t[b] (B,) and station x[p] (P,): :func:`bilinear`'s numbers, each time's and each
    station's bracket found once."""
    rows = np.empty(t.size, dtype=np.intp)
    row_weight = np.empty(t.size)
    for q in range(t.size):
        rows[q], row_weight[q] = bracket(t_grid, t[q])
    columns = np.empty(x.size, dtype=np.intp)
    column_weight = np.empty(x.size)
    for p in range(x.size):
        columns[p], column_weight[p] = bracket(x_grid, x[p])
    for q in range(t.size):
        i = rows[q]
        a = row_weight[q]
        for p in range(x.size):
            j = columns[p]
            w = corner_weights(a, column_weight[p])
            for k in range(components.size):
                out[k, q, p] = blend(stack[components[k]], i, j, w)
