"""Time integration and coupling settings of the wind/VBI solver."""

from __future__ import annotations

from dataclasses import dataclass

from sim_core.config import ConfigBase, param
from sim_core.errors import ConfigError


@dataclass(frozen=True, kw_only=True)
class SolverConfig(ConfigBase):
    """Newmark average acceleration with iteration on the contact forces.

    Each step the bridge and the vehicles are solved separately and iterated until
    ``||f_k - f_{k-1}||_2 / ||f_k||_2 < coupling_tolerance`` for the vector of all contact
    forces (static wheel loads included, so the norm is never zero while a vehicle is on
    the deck); at most ``max_iterations`` vehicle solves per step, else
    :class:`~sim_core.vbi.errors.CouplingError`.
    """

    dt_s: float = param(0.005, unit="s", doc="time step", gt=0.0, le=0.1)
    duration_s: float = param(
        0.0, unit="s", doc="simulated time; 0 = until the test car has left the deck", ge=0.0
    )
    coupling_tolerance: float = param(
        1.0e-8, doc="relative change of the contact forces that ends the iteration", gt=0.0
    )
    max_iterations: int = param(30, doc="maximum vehicle solves per step", ge=2)
    basis: str = param(
        "modal",
        doc="bridge unknowns: the full FE DOFs or the first n_modes modes",
        choices=("modal", "full"),
    )
    n_modes: int = param(60, doc="modes kept in the modal basis", ge=1)
    cable_update_interval_s: float = param(
        1.0,
        unit="s",
        doc="how often the cables' Ernst moduli follow the current tension (0 = never)",
        ge=0.0,
    )
    contact_table_step_m: float = param(
        0.25, unit="m", doc="station step of the tabulated deck contact operator", gt=0.0
    )
    input_block_steps: int = param(
        200,
        doc="steps whose time-only inputs (contact rows, road, vehicle wind, deck gusts) are "
        "tabulated at once; 1 = step by step (same numbers, slower)",
        ge=1,
        le=100000,
    )
    initial_state: str = param(
        "static",
        doc="bridge and vehicles start in static equilibrium under the t = 0 loads, or at rest",
        choices=("static", "rest"),
    )

    def check(self) -> None:
        if self.contact_table_step_m > 5.0:
            raise ConfigError(
                f"SolverConfig.contact_table_step_m = {self.contact_table_step_m} m is too "
                "coarse (must be <= 5 m)"
            )


def for_preset(name: str) -> SolverConfig:
    """Solver settings of a preset.

    ``kph``: 5 ms steps (the IMU's 200 Hz), 60 modes (up to about 3 Hz, above the car's
    own modes), until the test car has crossed. ``yang2004``: 1 ms steps (a 2.5 s crossing),
    full FE (the beam is small), a fine contact table.
    """
    if name == "kph":
        return SolverConfig()
    if name == "yang2004":
        return SolverConfig(dt_s=0.001, basis="full", contact_table_step_m=0.05)
    raise ConfigError(f"unknown preset {name!r} (known: kph, yang2004)")
