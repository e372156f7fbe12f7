"""A driver, not a metronome: the test car's speed over time on each pass (issue #17).

With ``driver.enabled`` each pass p drives its straight line at the speed

    v_p(t) = v0 e_p(t) (1 + sum_i a_i sin(2 pi f_i t + phi_i))

* v0 = ``test_car.speed_mps``; the slow variation has ``variation_components`` sinusoids
  with periods drawn uniformly in [0.5, 1.5] ``variation_period_s``, phases uniform and
  amplitudes a_i = ``variation_fraction`` w_i / sum(w), w_i uniform in [0.5, 1], so that
  |v / v0 - 1| <= ``variation_fraction`` at all times (a driver holding 72 km/h by eye:
  +-10 % over tens of seconds; the acceleration stays below v0 a 2 pi / (0.5 T), 0.84 m/s^2
  at 20 m/s, 10 %, T = 30 s);
* e_p(t) = 1, except with ``stop_and_go`` on each approach: a raised-cosine braking
  ``e = (1 + cos(pi tau / T_b)) / 2`` over T_b = pi v0 / (2 b) (peak deceleration b =
  ``braking_mps2``), a standstill of ``stop_s`` times a factor drawn in [0.5, 1.5], and a
  raised-cosine start over T_a = pi v0 / (2 a) (``accelerating_mps2``). The acceleration is
  continuous (a driver's jerk is finite). Without the variation the car stops with its mass
  centre ``stop_distance_m`` before the deck; the variation moves the stop by up to
  v0 sum a_i / (pi f_i) (about 10-20 m at the defaults).

The distance travelled s_p(t) = int_0^t v_p is integrated by the 3-point Gauss-Legendre rule
on a 0.1 s grid with nodes on the stop's four corners (where the acceleration has kinks), so
every cell is smooth: the rule is exact for polynomials of degree 5, its error per cell is
O(h^7 v^(6)), far below a micrometre. Between the nodes s is read by the cubic Hermite
interpolant of (s, v), so positions, speeds and accelerations agree to O(h^4). Beyond the
tabulated span (``DriveProfile.end_s``, past the run's end) the car keeps its last speed.

The draws come from one generator per run (the scenario's ``"driver"`` stream), pass after
pass, so the same scenario and seed give the same drives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sim_core.config import ConfigBase, param
from sim_core.errors import ConfigError

#: Integration cell of the travelled distance, s.
GRID_S = 0.1
_GAUSS_NODES = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])
_GAUSS_WEIGHTS = np.array([5.0, 8.0, 5.0]) / 9.0


@dataclass(frozen=True, kw_only=True)
class DriverConfig(ConfigBase):
    """How the test car's driver holds its speed (:mod:`sim_core.vehicle.driver`)."""

    enabled: bool = param(False, doc="vary the test car's speed (off: constant speed_mps)")
    variation_fraction: float = param(
        0.10, doc="largest |v / v0 - 1| of the slow speed variation", ge=0.0, le=0.5
    )
    variation_period_s: float = param(
        30.0, unit="s", doc="typical period of the slow variation", gt=1.0, le=3600.0
    )
    variation_components: int = param(3, doc="sinusoids in the slow variation", ge=1, le=20)
    stop_and_go: bool = param(False, doc="stop on each pass's approach, then go on")
    stop_distance_m: float = param(
        40.0, unit="m", doc="mass centre's stop before the deck's near end", ge=0.0
    )
    stop_s: float = param(
        5.0, unit="s", doc="mean standstill (drawn in [0.5, 1.5] times this)", ge=0.0, le=600.0
    )
    braking_mps2: float = param(
        2.0, unit="m/s^2", doc="peak deceleration of the stop", gt=0.0, le=8.0
    )
    accelerating_mps2: float = param(
        1.5, unit="m/s^2", doc="peak acceleration of the start", gt=0.0, le=5.0
    )

    def braking_s(self, speed_mps: float) -> float:
        """Duration of the raised-cosine braking from ``speed_mps``, s."""
        return math.pi * speed_mps / (2.0 * self.braking_mps2)

    def starting_s(self, speed_mps: float) -> float:
        """Duration of the raised-cosine start to ``speed_mps``, s."""
        return math.pi * speed_mps / (2.0 * self.accelerating_mps2)

    def braking_distance_m(self, speed_mps: float) -> float:
        """Distance of the raised-cosine braking from ``speed_mps``, ``v0 T_b / 2``, m."""
        return 0.5 * speed_mps * self.braking_s(speed_mps)

    def stop_shift_m(self, speed_mps: float) -> float:
        """The largest shift of the stop by the slow variation, ``v0 a T_max / pi`` with
        the longest period ``1.5 variation_period_s``, m."""
        return speed_mps * self.variation_fraction * 1.5 * self.variation_period_s / math.pi


def driver_for_preset(name: str) -> DriverConfig:
    """The driver of a preset: both presets drive at constant speed (the paper's car)."""
    if name in ("kph", "yang2004"):
        return DriverConfig()
    raise ConfigError(f"unknown preset {name!r} (known: kph, yang2004)")


@dataclass(frozen=True)
class Stop:
    """One stop-and-go: braking starts at ``brake_s``; standstill from ``halt_s`` for
    ``standstill_s``; the start lasts ``start_duration_s``; times in s."""

    brake_s: float
    braking_s: float
    standstill_s: float
    start_duration_s: float

    @property
    def halt_s(self) -> float:
        """When the car stands still."""
        return self.brake_s + self.braking_s

    @property
    def go_s(self) -> float:
        """When it starts again."""
        return self.halt_s + self.standstill_s

    @property
    def cruise_s(self) -> float:
        """When it is back at v0."""
        return self.go_s + self.start_duration_s

    @property
    def delay_s(self) -> float:
        """Time lost against driving on at v0: the standstill plus half of each ramp."""
        return self.standstill_s + 0.5 * (self.braking_s + self.start_duration_s)


class DriveProfile:
    """One pass's drive: speed ``v(t)`` (module docstring), the distance ``s(t)`` travelled
    since t = 0 and the acceleration, for any t >= 0 (the last speed beyond ``end_s``).

    Args:
        speed_mps: v0.
        amplitudes, frequencies_hz, phases_rad: the slow variation's sinusoids (K,).
        stop: the stop on the approach, or None.
        end_s: how far the distance is tabulated, s.
    """

    def __init__(
        self,
        *,
        speed_mps: float,
        amplitudes: NDArray[np.float64],
        frequencies_hz: NDArray[np.float64],
        phases_rad: NDArray[np.float64],
        stop: Stop | None,
        end_s: float,
    ) -> None:
        self.speed_mps = float(speed_mps)
        self.amplitudes = np.asarray(amplitudes, dtype=np.float64)
        self.frequencies_hz = np.asarray(frequencies_hz, dtype=np.float64)
        self.phases_rad = np.asarray(phases_rad, dtype=np.float64)
        self.stop = stop
        self.end_s = float(end_s)
        cells = max(math.ceil(self.end_s / GRID_S), 1)
        grid = np.arange(cells + 1, dtype=np.float64) * GRID_S
        if stop is not None:  # nodes on the stop's corners, where a(t) has kinks
            corners = np.array([stop.brake_s, stop.halt_s, stop.go_s, stop.cruise_s])
            near = np.min(np.abs(grid[:, None] - corners[None, :]), axis=1) < 1e-3 * GRID_S
            grid = np.union1d(grid[~near], corners[(corners > 0.0) & (corners < grid[-1])])
        self._nodes: NDArray[np.float64] = grid
        width = np.diff(grid)
        mid = 0.5 * (grid[:-1] + grid[1:])
        points = mid[:, None] + 0.5 * width[:, None] * _GAUSS_NODES[None, :]
        cell = 0.5 * width * (self.speed_fn(points) @ _GAUSS_WEIGHTS)
        self._travelled = np.concatenate([[0.0], np.cumsum(cell)])
        self._speeds = self.speed_fn(self._nodes)

    # -- the speed in closed form ----------------------------------------------------------
    def _envelope(self, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """e(t) and de/dt of the stop (1 and 0 without one)."""
        e = np.ones_like(t)
        de = np.zeros_like(t)
        stop = self.stop
        if stop is None:
            return e, de
        braking = (t >= stop.brake_s) & (t < stop.halt_s)
        tau = (t - stop.brake_s) / stop.braking_s
        e = np.where(braking, 0.5 * (1.0 + np.cos(np.pi * tau)), e)
        de = np.where(braking, -0.5 * np.pi / stop.braking_s * np.sin(np.pi * tau), de)
        e = np.where((t >= stop.halt_s) & (t < stop.go_s), 0.0, e)
        starting = (t >= stop.go_s) & (t < stop.cruise_s)
        tau = (t - stop.go_s) / stop.start_duration_s
        e = np.where(starting, 0.5 * (1.0 - np.cos(np.pi * tau)), e)
        de = np.where(starting, 0.5 * np.pi / stop.start_duration_s * np.sin(np.pi * tau), de)
        return e, de

    def _variation(
        self, t: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """1 + sum a_i sin(2 pi f_i t + phi_i) and its time derivative."""
        arg = 2.0 * np.pi * t[..., None] * self.frequencies_hz + self.phases_rad
        factor = 1.0 + np.sin(arg) @ self.amplitudes
        rate = np.cos(arg) @ (2.0 * np.pi * self.frequencies_hz * self.amplitudes)
        return factor, rate

    def speed_fn(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """v(t) in closed form, m/s (any shape)."""
        t = np.asarray(t, dtype=np.float64)
        e, _ = self._envelope(t)
        factor, _ = self._variation(t)
        return np.asarray(self.speed_mps * e * factor)

    # -- what the simulation reads ---------------------------------------------------------
    def speed(self, t_s: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """Speed (>= 0) at t_s, m/s."""
        t = np.asarray(t_s, dtype=np.float64)
        return self.speed_fn(np.minimum(np.maximum(t, 0.0), self._nodes[-1]))

    def acceleration(self, t_s: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """dv/dt at t_s along the car's heading, m/s^2 (0 outside the tabulated span)."""
        t = np.asarray(t_s, dtype=np.float64)
        e, de = self._envelope(t)
        factor, rate = self._variation(t)
        a = self.speed_mps * (de * factor + e * rate)
        return np.asarray(np.where((t >= 0.0) & (t <= self._nodes[-1]), a, 0.0))

    def travelled(self, t_s: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """Distance driven since t = 0 at t_s, m (cubic Hermite between the 0.1 s nodes)."""
        t = np.asarray(t_s, dtype=np.float64)
        nodes, s, v = self._nodes, self._travelled, self._speeds
        inside = np.minimum(np.maximum(t, 0.0), nodes[-1])
        k = np.clip(np.searchsorted(nodes, inside, side="right") - 1, 0, nodes.size - 2)
        h = nodes[k + 1] - nodes[k]
        u = (inside - nodes[k]) / h
        u2, u3 = u * u, u * u * u
        value = (
            (2.0 * u3 - 3.0 * u2 + 1.0) * s[k]
            + (u3 - 2.0 * u2 + u) * h * v[k]
            + (-2.0 * u3 + 3.0 * u2) * s[k + 1]
            + (u3 - u2) * h * v[k + 1]
        )
        beyond = np.maximum(t - nodes[-1], 0.0) * v[-1] + np.minimum(t, 0.0) * v[0]
        return np.asarray(value + beyond)

    def time_at(self, distance_m: float) -> float:
        """The first time the car has driven ``distance_m``, s (bisection on the
        interpolant, which never decreases)."""
        s = self._travelled
        if distance_m <= 0.0:
            return 0.0
        if distance_m >= s[-1]:
            return float(self._nodes[-1] + (distance_m - s[-1]) / self._speeds[-1])
        k = int(np.searchsorted(s, distance_m, side="left")) - 1
        low, high = float(self._nodes[k]), float(self._nodes[k + 1])
        for _ in range(60):
            mid = 0.5 * (low + high)
            if float(self.travelled(mid)) < distance_m:
                low = mid
            else:
                high = mid
        return high


def draw_profile(
    driver: DriverConfig,
    speed_mps: float,
    rng: np.random.Generator,
    *,
    stop_at_m: float | None,
    end_s: float,
) -> DriveProfile:
    """One pass's drive, tabulated to ``end_s``: the variation's draws, and a stop when
    ``stop_at_m`` (the distance from the car's t = 0 station to where it should stand) is
    given.

    The braking starts where a constant v0 would bring the car to its stop within the
    braking distance ``v0 T_b / 2``; the draws are made in a fixed order (periods, phases,
    weights, then the standstill factor) whether or not they are used.
    """
    k = driver.variation_components
    periods = driver.variation_period_s * rng.uniform(0.5, 1.5, k)
    phases = rng.uniform(0.0, 2.0 * np.pi, k)
    weights = rng.uniform(0.5, 1.0, k)
    standstill = driver.stop_s * float(rng.uniform(0.5, 1.5))
    amplitudes = driver.variation_fraction * weights / weights.sum()
    stop = None
    if driver.stop_and_go and stop_at_m is not None:
        braking_m = driver.braking_distance_m(speed_mps)
        brake_s = (stop_at_m - braking_m) / speed_mps
        if brake_s < 0.0:
            raise ConfigError(
                f"driver.stop_and_go: the car must brake {-brake_s:.1f} s before its start "
                f"(it needs {braking_m + driver.stop_distance_m:.0f} m of road "
                f"before the deck at {speed_mps:g} m/s; move test_car.start_x_m back or "
                "lower stop_distance_m)"
            )
        stop = Stop(
            brake_s=brake_s,
            braking_s=driver.braking_s(speed_mps),
            standstill_s=standstill,
            start_duration_s=driver.starting_s(speed_mps),
        )
    return DriveProfile(
        speed_mps=speed_mps,
        amplitudes=amplitudes,
        frequencies_hz=1.0 / periods,
        phases_rad=phases,
        stop=stop,
        end_s=end_s,
    )
