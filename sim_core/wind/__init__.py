"""Stochastic cross wind on the deck and the aerodynamic loads on deck and vehicles.

Implements section 3 of Yau et al. (the seed) with the decisions of DESIGN.md:

Configuration (:mod:`sim_core.wind.config`)
    :class:`WindConfig`, :class:`DeckAeroConfig`, :class:`VehicleAeroConfig`,
    :func:`van_aero`, :func:`for_preset`.
Spectra and coherence, eqs. 9 and 10b (:mod:`sim_core.wind.spectra`)
    :func:`shear_velocity`, :func:`spectrum`, :func:`band_variance`, :func:`coherence`.
Field simulation, eqs. 8 and 10 (:mod:`sim_core.wind.field`)
    :class:`SpectralWindGenerator` (FFT; ``WindConfig.frequency_indexing``: Deodatis'
    1996 double-indexed comb, the default, or the single-indexed one), :class:`SampledWindField`
    (``sample(t_s, x_m)``, bilinear), :class:`WindSample`, :func:`coherence_cholesky`.
Deck loads, eq. 5 (:mod:`sim_core.wind.deck`)
    :func:`deck_nodal_forces` (quasi-steady, relative velocity, (n, 6) in map axes),
    :func:`tributary_lengths`, :func:`section_coefficients`.
Vehicle loads, eq. 7 (:mod:`sim_core.wind.vehicle`)
    :func:`vehicle_aero_loads`, :class:`VehicleAeroLoads` (body frame FLU).
Checks (:mod:`sim_core.wind.statistics`)
    :func:`check_field`, :class:`FieldCheck`: variance, PSD and coherence against targets.

Frames: ``map`` is ENU with its origin at the side-span abutment on the deck axis, x along
the deck, y to the left of +x, z up. The mean wind blows toward ``direction_sign * y``.
"""

from sim_core.wind.config import (
    DeckAeroConfig,
    VehicleAeroConfig,
    WindConfig,
    for_preset,
    van_aero,
)
from sim_core.wind.deck import deck_nodal_forces, section_coefficients, tributary_lengths
from sim_core.wind.errors import WindError, WindInputError, WindTimeRangeError
from sim_core.wind.field import (
    SampledWindField,
    SpectralWindGenerator,
    WindSample,
    coherence_cholesky,
)
from sim_core.wind.spectra import band_variance, coherence, shear_velocity, spectrum
from sim_core.wind.statistics import FieldCheck, check_field
from sim_core.wind.vehicle import VehicleAeroLoads, vehicle_aero_loads

__all__ = [
    "DeckAeroConfig",
    "FieldCheck",
    "SampledWindField",
    "SpectralWindGenerator",
    "VehicleAeroConfig",
    "VehicleAeroLoads",
    "WindConfig",
    "WindError",
    "WindInputError",
    "WindSample",
    "WindTimeRangeError",
    "band_variance",
    "check_field",
    "coherence",
    "coherence_cholesky",
    "deck_nodal_forces",
    "for_preset",
    "section_coefficients",
    "shear_velocity",
    "spectrum",
    "tributary_lengths",
    "van_aero",
    "vehicle_aero_loads",
]
