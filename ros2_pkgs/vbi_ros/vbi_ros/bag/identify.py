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

Any estimator of the plug-in interface runs so (``method``, :mod:`sim_core.identify.plugin`):
the messages are gathered into blocks of :data:`BLOCK_S` of log time
(:class:`~sim_core.identify.plugin.SensorBlock`), fed in order; the built-in one's
estimates are those of feeding its engine message by message (it does not depend on the
interleaving).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from sim_core.identify import plugin
from sim_core.identify.averaging import AveragedSpectrum
from sim_core.identify.plugin import PluginEstimate
from sim_core.identify.tracker import EstimatorConfig
from vbi_ros import conversions, names
from vbi_ros.bag.errors import BagError
from vbi_ros.bag.reader import BagReader
from vbi_ros.results import modes_dicts


@dataclass
class IdentifyResult:
    """Everything the estimator produced over a bag, and the ground truth if recorded;
    ``pass_spectra``: each completed crossing's averaged spectrum (method welch with
    ``combine_passes``), for the change detection of ``vbi compare``."""

    estimates: list[PluginEstimate] = field(default_factory=list)
    imu_samples: int = 0
    odometry_samples: int = 0
    anemometer_samples: int = 0
    passes: int = 0
    resets: int = 0
    modes: list[dict[str, Any]] = field(default_factory=list)
    model: str = ""
    pass_spectra: tuple[AveragedSpectrum, ...] = ()

    @property
    def result(self) -> PluginEstimate | None:
        """The estimate that stands: the last crossing's final one, else the last one."""
        finals = [e for e in self.estimates if e.final]
        if finals:
            return finals[-1]
        return self.estimates[-1] if self.estimates else None


#: Log time of one block of messages fed to the estimator, s.
BLOCK_S = 1.0


class _Blocks:
    """Decoded messages gathered per stream until a block is cut."""

    def __init__(self) -> None:
        self.imu: list[tuple[int, Any, Any]] = []
        self.odometry: list[tuple[int, float, float]] = []
        self.anemometer: list[tuple[int, Any]] = []

    def __bool__(self) -> bool:
        return bool(self.imu or self.odometry or self.anemometer)

    def cut(self, end_ns: int) -> plugin.SensorBlock:
        imu, odom, wind = self.imu, self.odometry, self.anemometer
        self.imu, self.odometry, self.anemometer = [], [], []
        return plugin.SensorBlock(
            end_ns=end_ns,
            imu=plugin.ImuBlock(
                t_ns=np.array([m[0] for m in imu], dtype=np.int64),
                specific_force_mps2=np.array([m[1] for m in imu], np.float64).reshape(-1, 3),
                angular_velocity_rps=np.array([m[2] for m in imu], np.float64).reshape(-1, 3),
            ),
            odometry=plugin.OdometryBlock(
                t_ns=np.array([m[0] for m in odom], dtype=np.int64),
                x_m=np.array([m[1] for m in odom], dtype=np.float64),
                speed_mps=np.array([m[2] for m in odom], dtype=np.float64),
            ),
            anemometer=plugin.AnemometerBlock(
                t_ns=np.array([m[0] for m in wind], dtype=np.int64),
                relative_body_mps=np.array([m[1] for m in wind], np.float64).reshape(-1, 3),
            ),
        )


def identify(
    reader: BagReader,
    config: EstimatorConfig,
    *,
    imu_topic: str = names.IMU,
    odometry_topic: str = names.ODOMETRY,
    modes_topic: str = names.BRIDGE_MODES,
    anemometer_topic: str = names.VEHICLE_ANEMOMETER,
    scenario: Any | None = None,
    method: str = "estimator",
    settings: Mapping[str, Any] | None = None,
) -> IdentifyResult:
    """Run an estimator over the bag's IMU and odometry (and anemometer).

    ``method``: a built-in (default ``estimator``), run with ``config``, or a plug-in, run
    with ``settings`` on ``config``'s channel and deck. ``scenario`` gives the test car's
    nominal model (the preset's when None).

    Raises:
        BagError: the bag has no IMU or no odometry topic, or a message does not decode.
        PluginError: the plug-in failed.
    """
    from sim_core import scenario as scenario_module

    for topic in (imu_topic, odometry_topic):
        if topic not in reader.topics or reader.topics[topic].count == 0:
            raise BagError(
                f"{reader.path}: no {topic} messages in the bag "
                f"(topics: {', '.join(reader.topics) or 'none'})"
            )
    decode = reader.decoder()
    car = scenario if scenario is not None else scenario_module.preset("kph")
    context = replace(
        plugin.EstimatorContext.from_scenario(car, config.channel),
        bridge_start_m=config.bridge_start_m,
        bridge_end_m=config.bridge_end_m,
    )
    builtin = method in plugin.BUILTINS
    given = config.to_dict() if builtin else dict(settings or {})
    estimator = plugin.start(method, context, given)
    result = IdentifyResult()
    wanted = [imu_topic, odometry_topic]
    if modes_topic in reader.topics:
        wanted.append(modes_topic)
    wind_wanted = config.compensates_wind if builtin else True
    if wind_wanted and anemometer_topic in reader.topics:
        wanted.append(anemometer_topic)
    pending = _Blocks()
    block_ns = round(BLOCK_S * 1e9)
    block_end: int | None = None
    for raw in reader.messages(topics=wanted):
        if block_end is None:
            block_end = raw.log_time_ns + block_ns
        if raw.log_time_ns >= block_end and pending:
            result.estimates += plugin.feed(method, estimator, pending.cut(block_end))
            block_end = raw.log_time_ns + block_ns
        msg = decode(raw)
        if raw.topic == imu_topic:
            pending.imu.append(conversions.imu_arrays(msg))
            result.imu_samples += 1
        elif raw.topic == odometry_topic:
            t_ns = conversions.time_to_ns(msg.header.stamp)
            pending.odometry.append(
                (t_ns, float(msg.pose.pose.position.x), float(msg.twist.twist.linear.x))
            )
            result.odometry_samples += 1
        elif raw.topic == anemometer_topic:
            pending.anemometer.append(conversions.vector3_stamped_arrays(msg))
            result.anemometer_samples += 1
        else:
            result.model = str(msg.model)
            result.modes = modes_dicts(msg)
    if pending:
        result.estimates += plugin.feed(method, estimator, pending.cut(block_end or 0))
    result.estimates += plugin.finish(method, estimator)
    result.passes = int(
        getattr(estimator, "passes_completed", sum(1 for e in result.estimates if e.final))
    )
    result.resets = int(getattr(estimator, "resets", 0))
    result.pass_spectra = tuple(getattr(estimator, "pass_spectra", ()))
    return result
