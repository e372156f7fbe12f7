"""Adapters from the wind package (:mod:`sim_core.wind`) to the solver's load protocols.

The deck sees the quasi-steady buffeting forces of ``sim_core.wind.deck`` (eq. 5 with
aerodynamic damping) at its nodes, from the gusts averaged over each node's tributary;
each vehicle sees Baker's (1991) quasi-steady loads of ``sim_core.wind.vehicle`` (eq. 7)
with the wind sampled at its own station (the field holds the end station's value beyond
the deck, i.e. on the approach road).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim_core.wind.config import VehicleAeroConfig, WindConfig
from sim_core.wind.deck import buffeting_nodal_forces, buffeting_parameters, deck_nodal_forces
from sim_core.wind.discretisation import tributary_average_operator
from sim_core.wind.field import SampledWindField, WindSample
from sim_core.wind.vehicle import vehicle_aero_loads


class FieldDeckLoad:
    """Buffeting loads on the deck nodes from a sampled wind field.

    Each node's gusts are the field's averaged over the node's tributary with its hat
    function, from the values at the field's stations (``A`` of
    :func:`sim_core.wind.discretisation.tributary_average_operator`): the work-equivalent
    nodal share of a load linear in the gust. Sampling the field at the nodes instead
    would treat each node's 4-6 m tributary as fully coherent, which over-weights the
    generalised force of modes whose coherence length V0 / (lambda f) is shorter (L2's
    PSD by about 1.2-1.4 at 1.15 Hz; docs/wind_discretisation.md).

    Args:
        field: the wind field (time span must cover the run).
        config: the wind configuration (mean speed, direction, deck coefficients).
        x_m: deck node stations (n_nodes,) m.
        tributary_m: tributary lengths (n_nodes,) m.
    """

    def __init__(
        self,
        field: SampledWindField,
        config: WindConfig,
        x_m: NDArray[np.float64],
        tributary_m: NDArray[np.float64],
    ) -> None:
        self.field = field
        self.config = config
        self.x_m = np.asarray(x_m, dtype=np.float64)
        self.tributary_m = np.asarray(tributary_m, dtype=np.float64)
        self.stations_m = np.asarray(field.x_m, dtype=np.float64)
        self._average = tributary_average_operator(self.stations_m, self.x_m)
        # The checks of deck_nodal_forces, once (a bad input raises here).
        zeros = np.zeros(self.x_m.size)
        deck_nodal_forces(
            tributary_m=self.tributary_m, gust=WindSample(zeros, zeros, zeros), config=config
        )

    def horizon_s(self) -> float:
        """The latest time the field can serve now, s (:func:`field_horizon_s`)."""
        return field_horizon_s(self.field)

    def kernel_parameters(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
        """``(params, tables, tributary lengths)`` of the buffeting kernel
        (:func:`~sim_core.wind.deck.buffeting_parameters`), so that the solver's step
        kernel evaluates :meth:`forces_from_gusts` itself; None in calm air."""
        if not self.config.enabled:
            return None
        params, tables = buffeting_parameters(self.config)
        return params, tables, np.ascontiguousarray(self.tributary_m)

    def deck_forces(
        self, t_s: float, displacement: NDArray[np.float64], velocity: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Nodal forces (n_nodes, 6) in map axes at time t_s for the deck's motion."""
        u, w = self.gusts(np.array([t_s]))
        return self.forces_from_gusts(u[0], w[0], displacement, velocity)

    def gusts(self, t_s: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Gusts u and w (B, n_nodes) of the nodes' tributaries at times t_s (B,), m/s
        (elementwise in time, so a block of steps gets the values of step-by-step
        sampling)."""
        gust_u, gust_w = self.field.sample_grid(t_s, self.stations_m, ("u", "w"))
        return (self._average @ gust_u.T).T, (self._average @ gust_w.T).T

    def forces_from_gusts(
        self,
        u_mps: NDArray[np.float64],
        w_mps: NDArray[np.float64],
        displacement: NDArray[np.float64],
        velocity: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Nodal forces (n_nodes, 6) for gusts (n_nodes,) from :meth:`gusts` (the
        arrays come from the solver, checked here once: see ``buffeting_nodal_forces``)."""
        if not self.config.enabled:
            return np.zeros((self.x_m.size, 6))
        return buffeting_nodal_forces(
            self.tributary_m, u_mps, w_mps, self.config, displacement, velocity
        )


def field_horizon_s(field: Any) -> float:
    """The latest time a wind source can serve, s: a sampled field's last sample; for a
    live :class:`~sim_core.vbi.wind_stream.WindStream`, one field step before its latest
    row (as the simulator node waits, so that a query on a grid time uses the same two
    rows as in a pre-generated field)."""
    covered = getattr(field, "covered_until_s", None)
    if covered is not None:
        return float(covered) - float(field.dt_s)
    return float(field.t_end_s)


class FieldVehicleLoad:
    """Baker (1991) loads on vehicles at their own stations from a sampled wind field."""

    def __init__(
        self, field: SampledWindField, aero: VehicleAeroConfig, air_density_kgpm3: float
    ) -> None:
        self.field = field
        self.aero = aero
        self.air_density_kgpm3 = air_density_kgpm3

    def horizon_s(self) -> float:
        """The latest time the field can serve now, s (:func:`field_horizon_s`)."""
        return field_horizon_s(self.field)

    def vehicle_forces(
        self, t_s: float, x_m: NDArray[np.float64], speed_mps: float
    ) -> NDArray[np.float64]:
        """(Fx, Fy, Fz, Mx, My, Mz) (n, 6) FLU at the mass centres of vehicles at x_m."""
        x = np.asarray(x_m, dtype=np.float64)
        return self.vehicle_forces_many(np.array([t_s]), x[None, :], speed_mps)[0]

    def vehicle_forces_many(
        self,
        t_s: NDArray[np.float64],
        x_m: NDArray[np.float64],
        speed_mps: float | NDArray[np.float64],
        heading: int | None = None,
    ) -> NDArray[np.float64]:
        """The loads (B, n, 6) for times t_s (B,) and stations x_m (B, n), elementwise, at
        signed speeds ``speed_mps`` (one, or (B, n)) along map x; ``heading`` (+1/-1) is
        the way the vehicles face (default: the speed's sign; needed for a car standing
        still)."""
        x = np.asarray(x_m, dtype=np.float64)
        t = np.broadcast_to(np.asarray(t_s, dtype=np.float64).reshape(-1, 1), x.shape)
        wind = self.field.velocity_map(t, x)
        loads = vehicle_aero_loads(
            np.broadcast_to(np.asarray(speed_mps, dtype=np.float64), x.shape),
            wind,
            self.aero,
            air_density_kgpm3=self.air_density_kgpm3,
            heading=heading,
        )
        return loads.wrench_body
