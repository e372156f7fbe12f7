"""The ceiling of a drive-by method: the estimator fed the deck's own motion under the car.

``deck-truth`` is a scoring-only method, an *oracle*: it reads the simulator's ground truth,
the deck's displacement at the front axle's contact (``CrossingResult.deck_lateral_m`` and
``deck_vertical_m``, map axes), which no sensor of a real car gives. It exists so that a
campaign can say how much of an estimator's error is the car's (its own dynamics, the wind
on it, its sensors) and how much is the data's: the same crossings, the same on-deck windows,
the same averaging and confirmation, but the contact point's acceleration itself in place
of the IMU. It is not a plug-in and cannot run in the live graph.

The record it is fed (:func:`deck_truth_record`):

* specific force: the deck's acceleration at the contact, ``d^2/dt^2`` of the displacement
  by second-order central differences (``numpy.gradient`` twice) on the true sample times,
  turned into the car's body axes (body y = map y times the driving direction, the sign of
  the station's rate; body z = map z), without noise or gravity;
* every sample received, stamped with its true time (no clock errors, no gaps);
* gyro zero and no anemometer readings: nothing to remove. The estimator runs with
  ``remove_vehicle = False`` (:func:`deck_truth_config`), so it analyses the channel as it
  is; its band, windows, span breaks and confirmation are the run's.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: The method's name in campaigns (``score.methods``) and in the rows.
DECK_TRUTH = "deck-truth"


def deck_acceleration_body_mps2(result: Any) -> NDArray[np.float64]:
    """(K, 3) the deck's acceleration at the front axle's contact in the car's body axes
    (x 0, y, z), m/s^2: second central differences of the ground-truth displacement on
    ``result.t_s``, map y turned by the driving direction (sign of ``d x_m / dt``)."""
    t = np.asarray(result.t_s, dtype=np.float64)
    out = np.zeros((t.size, 3))
    if t.size < 3:
        return out
    lateral = np.gradient(np.gradient(np.asarray(result.deck_lateral_m, dtype=np.float64), t), t)
    vertical = np.gradient(np.gradient(np.asarray(result.deck_vertical_m, dtype=np.float64), t), t)
    heading = np.where(np.gradient(np.asarray(result.x_m, dtype=np.float64), t) < 0.0, -1.0, 1.0)
    out[:, 1] = heading * lateral
    out[:, 2] = vertical
    return out


def deck_truth_record(result: Any) -> Any:
    """``result`` (a :class:`~sim_core.vbi.simulate.CrossingResult`) with the IMU replaced
    by the deck's motion under the car: every sample received at its true time, specific
    force :func:`deck_acceleration_body_mps2`, gyro zero, no anemometer readings."""
    t_ns = np.round(np.asarray(result.t_s) * 1e9).astype(np.int64)
    return dataclasses.replace(
        result,
        imu_specific_force_mps2=deck_acceleration_body_mps2(result),
        imu_angular_velocity_rps=np.zeros((t_ns.size, 3)),
        imu_stamp_ns=t_ns,
        imu_received=np.ones(t_ns.size, dtype=bool),
        anemometer_t_s=np.zeros(0),
        anemometer_mps=np.zeros((0, 3)),
    )


def deck_truth_config(config: Any) -> Any:
    """The run's estimator settings with nothing to remove (the record is the contact
    point's own motion): ``remove_vehicle = False``, method welch."""
    return config.replace(method="welch", remove_vehicle=False)
