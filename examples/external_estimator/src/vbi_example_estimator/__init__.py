"""An example vbi estimator plug-in: a Welch peak-picker over each crossing.

Registered as ``example`` (entry-point group ``vbi.estimators``). It uses only what the
interface hands it (:mod:`sim_core.identify.plugin`): the IMU and odometry blocks and the
map's pass boundaries; not the car's model.
"""

from __future__ import annotations

from vbi_example_estimator.welch import WelchPeakPicker

__all__ = ["WelchPeakPicker"]
