"""Load interfaces of the coupled solver: aerodynamic loads on the deck and on vehicles.

The solver asks for loads only through these two protocols, so that tests can feed any
load and the wind package (:mod:`sim_core.wind`) plugs in through small adapters. A load
may also offer the batch forms that the solver then uses to tabulate a block of steps at
once: ``vehicle_forces_many(t_s (B,), x_m (B, n), speed_mps) -> (B, n, 6)`` for a vehicle
load, and ``gusts(t_s (B,))`` with ``forces_from_gusts(u, w, displacement, velocity)`` for a
deck load (:mod:`sim_core.vbi.wind_loads`); they must equal the step-by-step calls.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray


class DeckLoad(Protocol):
    """Nodal loads on the deck axis (e.g. buffeting with aerodynamic damping, eq. 5)."""

    def deck_forces(
        self,
        t_s: float,
        displacement: NDArray[np.float64],
        velocity: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Forces and moments (n_nodes, 6) in map axes at the deck nodes.

        Args:
            t_s: time, s.
            displacement: (ux, uy, uz, rx, ry, rz) of each deck node (n_nodes, 6), m, rad.
            velocity: their rates (n_nodes, 6), m/s, rad/s.
        """
        ...


class VehicleLoad(Protocol):
    """Loads on vehicle bodies at their mass centres (e.g. Baker 1991, eq. 7)."""

    def vehicle_forces(
        self, t_s: float, x_m: NDArray[np.float64], speed_mps: float
    ) -> NDArray[np.float64]:
        """(Fx, Fy, Fz, Mx, My, Mz) (n, 6) in body FLU for vehicles at stations x_m (n,)."""
        ...


class NoDeckLoad:
    """Calm air on the deck."""

    def __init__(self, n_nodes: int) -> None:
        self._zeros = np.zeros((n_nodes, 6))

    def deck_forces(
        self, t_s: float, displacement: NDArray[np.float64], velocity: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Zero loads (n_nodes, 6)."""
        return self._zeros


class NoVehicleLoad:
    """Calm air around the vehicles."""

    def vehicle_forces_many(
        self,
        t_s: NDArray[np.float64],
        x_m: NDArray[np.float64],
        speed_mps: float | NDArray[np.float64],
        heading: int | None = None,
    ) -> NDArray[np.float64]:
        """Zero loads (B, n, 6) for stations x_m (B, n)."""
        return np.zeros((*np.asarray(x_m).shape, 6))

    def vehicle_forces(
        self, t_s: float, x_m: NDArray[np.float64], speed_mps: float
    ) -> NDArray[np.float64]:
        """Zero loads (n, 6)."""
        return np.zeros((np.asarray(x_m).size, 6))
