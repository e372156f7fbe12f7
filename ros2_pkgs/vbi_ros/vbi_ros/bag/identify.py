"""Offline identification over a bag: the estimator node's code, fed from the recording.

The IMU and odometry messages are decoded (rosbags, from the bag's own schemas) and fed in
log-time order to :class:`sim_core.identify.tracker.OnlineEstimator`, exactly as the
estimator node feeds it (stamp, specific force and angular velocity through
:mod:`vbi_ros.conversions`); the
tracker does not depend on the interleaving of the two streams, so the estimates equal the
node's on a replay of the same bag. The roof anemometer's ``/vehicle/anemometer``, when the
bag holds it, is fed too (the wind compensation of the lateral channel); a bag without it is
analysed without. When the bag holds ``/bridge/modes`` (the model's ground truth), the
result's peaks can be matched to the modes (:func:`vbi_ros.results.classify_against_modes`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sim_core.identify.averaging import AveragedSpectrum
from sim_core.identify.tracker import Estimate, EstimatorConfig, OnlineEstimator
from vbi_ros import conversions, names
from vbi_ros.bag.errors import BagError
from vbi_ros.bag.reader import BagReader
from vbi_ros.results import modes_dicts


@dataclass
class IdentifyResult:
    """Everything the estimator produced over a bag, and the ground truth if recorded;
    ``pass_spectra``: each completed crossing's averaged spectrum (method welch with
    ``combine_passes``), for the change detection of ``vbi compare``."""

    estimates: list[Estimate] = field(default_factory=list)
    imu_samples: int = 0
    odometry_samples: int = 0
    anemometer_samples: int = 0
    passes: int = 0
    resets: int = 0
    modes: list[dict[str, Any]] = field(default_factory=list)
    model: str = ""
    pass_spectra: tuple[AveragedSpectrum, ...] = ()

    @property
    def result(self) -> Estimate | None:
        """The estimate that stands: the last crossing's final one, else the last one."""
        finals = [e for e in self.estimates if e.final]
        if finals:
            return finals[-1]
        return self.estimates[-1] if self.estimates else None


def identify(
    reader: BagReader,
    config: EstimatorConfig,
    *,
    imu_topic: str = names.IMU,
    odometry_topic: str = names.ODOMETRY,
    modes_topic: str = names.BRIDGE_MODES,
    anemometer_topic: str = names.VEHICLE_ANEMOMETER,
    scenario: Any | None = None,
) -> IdentifyResult:
    """Run the online estimator over the bag's IMU and odometry.

    ``scenario`` gives the test car's model when the config removes the vehicle
    (:meth:`OnlineEstimator.for_scenario`, as the node builds it).

    Raises:
        BagError: the bag has no IMU or no odometry topic, or a message does not decode.
    """
    for topic in (imu_topic, odometry_topic):
        if topic not in reader.topics or reader.topics[topic].count == 0:
            raise BagError(
                f"{reader.path}: no {topic} messages in the bag "
                f"(topics: {', '.join(reader.topics) or 'none'})"
            )
    decode = reader.decoder()
    estimator = (
        OnlineEstimator.for_scenario(config, scenario)
        if scenario is not None
        else OnlineEstimator(config)
    )
    result = IdentifyResult()
    wanted = [imu_topic, odometry_topic]
    if modes_topic in reader.topics:
        wanted.append(modes_topic)
    if config.compensates_wind and anemometer_topic in reader.topics:
        wanted.append(anemometer_topic)
    for raw in reader.messages(topics=wanted):
        msg = decode(raw)
        if raw.topic == imu_topic:
            t_ns, force, rate = conversions.imu_arrays(msg)
            result.estimates += estimator.add_imu(t_ns, force, rate)
            result.imu_samples += 1
        elif raw.topic == odometry_topic:
            t_ns = conversions.time_to_ns(msg.header.stamp)
            result.estimates += estimator.add_odometry(t_ns, msg.pose.pose.position.x)
            result.odometry_samples += 1
        elif raw.topic == anemometer_topic:
            result.estimates += estimator.add_anemometer(*conversions.vector3_stamped_arrays(msg))
            result.anemometer_samples += 1
        else:
            result.model = str(msg.model)
            result.modes = modes_dicts(msg)
    result.passes = estimator.passes_completed
    result.resets = estimator.resets
    result.pass_spectra = estimator.pass_spectra
    return result
