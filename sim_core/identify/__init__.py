"""Frequency identification from a vehicle's response.

Offline helpers: :func:`amplitude_spectrum` (windowed, zero-padded FFT with window-gain
correction), :func:`find_peaks_in_band` (largest local maxima in a band) and
:func:`refine_peak` (log-parabolic interpolation); the online estimator
(:mod:`sim_core.identify.tracker`) builds on them.

Estimator building blocks: :func:`average_psd` (Welch averaging over windows, on-bridge
segments and passes on one grid, :mod:`~sim_core.identify.averaging`), :func:`assess_peaks`,
:func:`detect_change` and :func:`jackknife_frequency` (peak confidence, frequency change
detection and a campaign's frequency with its standard error,
:mod:`~sim_core.identify.confidence`), :func:`recover_lateral_contact` (the test car's own
dynamics removed from the lateral channel: contact-point response,
:mod:`~sim_core.identify.vehicle_removal`) and :func:`recover_vertical_contact` (the same for
the vertical channel, with the road profile cancelled by the two axles,
:mod:`~sim_core.identify.vertical_contact`).
"""

from sim_core.identify.averaging import (
    AveragedSpectrum,
    AveragingConfig,
    average_psd,
    combine,
    on_bridge_segments,
)
from sim_core.identify.confidence import (
    ChangeConfig,
    ConfidenceConfig,
    FrequencyChange,
    FrequencyEstimate,
    PeakConfidence,
    assess_peaks,
    detect_change,
    jackknife_frequency,
    noise_floor_psd,
)
from sim_core.identify.errors import IdentifyError, SpectrumInputError
from sim_core.identify.spectrum import (
    WINDOWS,
    Peak,
    Spectrum,
    amplitude_spectrum,
    find_peaks_in_band,
    refine_peak,
)
from sim_core.identify.vehicle_removal import (
    ContactRecoveryConfig,
    ContactResponse,
    LateralContactModel,
    recover_from_crossing,
    recover_lateral_contact,
)
from sim_core.identify.vertical_contact import (
    VerticalContactModel,
    VerticalContactResponse,
    VerticalRecoveryConfig,
    recover_vertical_contact,
)

__all__ = [
    "WINDOWS",
    "AveragedSpectrum",
    "AveragingConfig",
    "ChangeConfig",
    "ConfidenceConfig",
    "ContactRecoveryConfig",
    "ContactResponse",
    "FrequencyChange",
    "FrequencyEstimate",
    "IdentifyError",
    "LateralContactModel",
    "Peak",
    "PeakConfidence",
    "Spectrum",
    "SpectrumInputError",
    "VerticalContactModel",
    "VerticalContactResponse",
    "VerticalRecoveryConfig",
    "amplitude_spectrum",
    "assess_peaks",
    "average_psd",
    "combine",
    "detect_change",
    "find_peaks_in_band",
    "jackknife_frequency",
    "noise_floor_psd",
    "on_bridge_segments",
    "recover_from_crossing",
    "recover_lateral_contact",
    "recover_vertical_contact",
    "refine_peak",
]
