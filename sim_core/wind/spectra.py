"""Turbulence spectra and coherence of the seed's section 3.3 (eqs. 9 and 10b).

All spectra are one-sided power spectral densities per Hz, ``S(n)`` in (m/s)^2/Hz at the
frequency ``n = omega / 2 pi`` (DESIGN.md), so that the variance is ``integral_0^inf S dn``.
With the reduced frequency ``f = n z / V0`` and the shear velocity ``u* = K V0 / ln(z/z0)``
(the seed's U-bar)::

    S(n) = a u*^2 (z / V0) / (1 + b f)^(5/3)

with ``(a, b) = (200, 50)`` for the along-wind component u (eq. 9a, Kaimal; variance
``6 u*^2``) and ``(15, 9.5)`` for the horizontal across-wind component v (eq. 9b; variance
``2.37 u*^2``). For the vertical component the literature (Panofsky & McCormick, quoted by
Simiu & Scanlan 1996, ch. 2) has ``S_w = 3.36 u*^2 (z/V0) / (1 + 10 f^(5/3))``
(variance ``1.67 u*^2``); the seed prints ``[1 + 10 f]^(5/3)`` (variance ``0.50 u*^2``). The
literature form is the default, the seed's an option.

The coherence between two points a distance ``l`` apart (eq. 10b) is
``C(n) = exp(-lambda n l / V0)``, a real (co-)coherence of the velocity, not squared.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import quad

from sim_core.errors import ConfigError

Component = Literal["u", "v", "w"]
VerticalForm = Literal["literature", "seed"]
FloatArray = NDArray[np.float64]

#: (a, b) of eq. 9 for the along-wind (u) and across-wind horizontal (v) components.
_KAIMAL: dict[str, tuple[float, float]] = {"u": (200.0, 50.0), "v": (15.0, 9.5)}
#: Numerator and reduced-frequency factor of the vertical spectrum (eq. 9c).
_VERTICAL_A = 3.36
_VERTICAL_B = 10.0


def shear_velocity(
    mean_speed_mps: float, height_m: float, roughness_m: float, von_karman: float = 0.4
) -> float:
    """Shear (friction) velocity u* = K V0 / ln(z / z0) of the seed's eq. 9, m/s."""
    if height_m <= roughness_m:
        raise ConfigError(f"height_m = {height_m!r} m must exceed roughness_m = {roughness_m!r}")
    return von_karman * mean_speed_mps / math.log(height_m / roughness_m)


def spectrum(
    component: Component,
    n_hz: ArrayLike,
    *,
    mean_speed_mps: float,
    height_m: float,
    shear_velocity_mps: float,
    vertical_form: VerticalForm = "literature",
) -> NDArray[np.float64]:
    """One-sided PSD per Hz of a turbulence component at frequencies ``n_hz`` (eq. 9).

    Args:
        component: ``"u"`` along the mean wind, ``"v"`` horizontal across it, ``"w"`` up.
        n_hz: frequencies, Hz, any shape, >= 0.
        mean_speed_mps: V0 at ``height_m``, > 0.
        height_m: z.
        shear_velocity_mps: u*.
        vertical_form: form of the vertical spectrum (see module docstring).

    Returns:
        S(n) in (m/s)^2/Hz, the shape of ``n_hz``.
    """
    if mean_speed_mps <= 0.0:
        raise ConfigError(f"mean_speed_mps = {mean_speed_mps!r} must be > 0 for a spectrum")
    n = np.asarray(n_hz, dtype=float)
    scale = height_m / mean_speed_mps
    f = n * scale
    if component in _KAIMAL:
        a, b = _KAIMAL[component]
        return a * shear_velocity_mps**2 * scale / (1.0 + b * f) ** (5.0 / 3.0)
    if component == "w":
        if vertical_form == "literature":
            denominator = 1.0 + _VERTICAL_B * np.abs(f) ** (5.0 / 3.0)
        elif vertical_form == "seed":
            denominator = (1.0 + _VERTICAL_B * f) ** (5.0 / 3.0)
        else:
            raise ConfigError(f"vertical_form = {vertical_form!r} is not 'literature' or 'seed'")
        return _VERTICAL_A * shear_velocity_mps**2 * scale / denominator
    raise ConfigError(f"component = {component!r} is not one of 'u', 'v', 'w'")


def band_variance(
    component: Component,
    low_hz: float,
    high_hz: float,
    *,
    mean_speed_mps: float,
    height_m: float,
    shear_velocity_mps: float,
    vertical_form: VerticalForm = "literature",
) -> float:
    """Integral of :func:`spectrum` from ``low_hz`` to ``high_hz``, (m/s)^2.

    Closed form for the Kaimal-type forms, ``(3 a / 2 b) u*^2 [(1 + b f)^(-2/3)]`` between
    the limits; adaptive quadrature (scipy) for the literature vertical form.
    """
    if not 0.0 <= low_hz <= high_hz:
        raise ConfigError(f"band [{low_hz!r}, {high_hz!r}] Hz must satisfy 0 <= low <= high")
    scale = height_m / mean_speed_mps
    if component in _KAIMAL or (component == "w" and vertical_form == "seed"):
        a, b = _KAIMAL.get(component, (_VERTICAL_A, _VERTICAL_B))

        def primitive(n: float) -> float:
            return -1.5 * a / b * shear_velocity_mps**2 * (1.0 + b * n * scale) ** (-2.0 / 3.0)

        return primitive(high_hz) - primitive(low_hz)
    value, _ = quad(
        lambda n: float(
            spectrum(
                component,
                n,
                mean_speed_mps=mean_speed_mps,
                height_m=height_m,
                shear_velocity_mps=shear_velocity_mps,
                vertical_form=vertical_form,
            )
        ),
        low_hz,
        high_hz,
        limit=200,
    )
    return value


def cell_variances(
    component: Component,
    edges_hz: ArrayLike,
    *,
    mean_speed_mps: float,
    height_m: float,
    shear_velocity_mps: float,
    vertical_form: VerticalForm = "literature",
    nodes: int = 8,
) -> FloatArray:
    """Integrals of :func:`spectrum` over the cells between consecutive ``edges_hz``.

    Gauss-Legendre quadrature with ``nodes`` points per cell. The spectra are smooth on every
    cell but steepest in the first ones, near 0 Hz. Against 128 nodes, 8 nodes are accurate
    to 1e-15 (u) and 8e-10 (w, worst in the first cell) on the KPH preset's cells of
    dn = 1/600 Hz, and to 1e-6 (u) and 1e-7 (w) on cells of 0.05 Hz. Shape
    ``(len(edges_hz) - 1,)``.
    """
    edges = np.asarray(edges_hz, dtype=float)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0.0) or edges[0] < 0.0:
        raise ConfigError("edges_hz must be a strictly increasing 1D array of frequencies >= 0")
    points, weights = np.polynomial.legendre.leggauss(nodes)
    half = 0.5 * np.diff(edges)
    centre = 0.5 * (edges[1:] + edges[:-1])
    n = centre[:, None] + half[:, None] * points[None, :]
    values = spectrum(
        component,
        n,
        mean_speed_mps=mean_speed_mps,
        height_m=height_m,
        shear_velocity_mps=shear_velocity_mps,
        vertical_form=vertical_form,
    )
    return half * (values @ weights)


def coherence(
    n_hz: ArrayLike, separation_m: ArrayLike, *, mean_speed_mps: float, decay: float
) -> NDArray[np.float64]:
    """Exponential coherence C = exp(-lambda n l / V0) of eq. 10b (broadcast shapes)."""
    n = np.asarray(n_hz, dtype=float)
    sep = np.abs(np.asarray(separation_m, dtype=float))
    return np.exp(-decay * n * sep / mean_speed_mps)
