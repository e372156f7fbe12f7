"""Estimator node: the bridge's lateral (or vertical) frequencies from the test car's IMU.

Subscribes ``/vehicle/imu/data_raw`` and ``/vehicle/odom`` (reliable: every sample); publishes, at
every hop of :class:`sim_core.identify.tracker.OnlineEstimator`,
``/estimator/lateral_frequencies`` (FrequencyEstimate, reliable), ``/estimator/spectrum``
(Spectrum, reliable) and ``/diagnostics``. The estimator's settings are its parameters (the
fields of ``EstimatorConfig``); by default the deck extent comes from the scenario, and so
does the test car's model that the default method needs to remove the car's own response
(``OnlineEstimator.for_scenario``; the IMU's gyro is used with it). On the lateral channel it
also subscribes ``/vehicle/anemometer`` (reliable) and takes the car's response to the wind on
its body out (``wind_compensation``, :mod:`sim_core.identify.wind_compensation`); without
that topic it analyses without it. With ``channel:=vertical``
the other parameters default to ``EstimatorConfig.vertical()`` (band, windows) and the node
publishes ``/estimator/vertical_frequencies`` and ``/estimator/vertical_spectrum`` instead, so
that a lateral and a vertical estimator can run side by side (``vbi launch --vertical``).
A jump back in time (a looping replay) resets it.

The node hosts any estimator of the plug-in interface (:mod:`sim_core.identify.plugin`):
parameter ``estimator`` names it (default ``estimator``, the built-in; ``vbi estimators``
lists the installed ones; ``module:attribute`` works too). A built-in takes the fields of
``EstimatorConfig`` as its parameters; any other plug-in takes every parameter it is given
at start other than the node's own (``scenario``, ``seed``, ``use_sim_time``, ``estimator``,
``channel``, ``result_file``) as its settings, read-only. Each callback's burst of one
stream's messages is one :class:`~sim_core.identify.plugin.SensorBlock`. A plug-in that
raises or returns what the interface does not allow is stopped: one error line in the log
and an ERROR on ``/diagnostics``; the node stays up.

With ``result_file`` set, it writes there (JSON) every final estimate (one per crossing) and
the modes it heard on ``/bridge/modes``, which ``vbi launch`` prints next to each other at
the end of a run. Its parameters are read-only (a live ``vbi param set`` is refused, with
that reason): ``channel`` chooses the topics it subscribes and publishes, and ``window_s``
and ``hop_s`` fix the frequency resolution of every window's spectrum and the windows that
a crossing's average combines, so a change in the middle of a crossing would average
spectra of different resolutions; set them at start.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import Imu
from vbi_interfaces.msg import (
    FrequencyEstimate,
    ModalFrequencies,
    PeakEstimate,
    Spectrum,
    SpectrumChannel,
)

from sim_core.identify import plugin
from sim_core.identify.plugin import PluginError, PluginEstimate
from sim_core.identify.tracker import EstimatorConfig
from vbi_ros import conversions, names, qos
from vbi_ros.nodes.runner import queued, run_node, use_sim_time
from vbi_ros.parameters import config_from_parameters, declare_config, declare_scenario
from vbi_ros.results import estimate_dict, modes_dicts

METHOD = "hann-fft-zeropad-logparabolic"


#: The node's own parameters: never a plug-in's settings.
NODE_PARAMETERS = frozenset(
    {"scenario", "seed", "use_sim_time", "estimator", "channel", "result_file"}
)


#: Most queued messages of one stream taken in one callback (``runner.queued``).
_BURST = 64


def _or_nan(value: float | None) -> float:
    return float("nan") if value is None else float(value)


def estimate_message(
    estimate: PluginEstimate, channel: str, method: str = METHOD
) -> FrequencyEstimate:
    """The FrequencyEstimate of one estimate (a measure the plug-in did not give: NaN)."""
    msg = FrequencyEstimate()
    msg.header.stamp = conversions.ns_to_time(estimate.window_end_ns)
    msg.header.frame_id = names.IMU_FRAME
    msg.channel = channel
    msg.method = (estimate.method or method) + ("-final" if estimate.final else "")
    msg.peaks = [
        PeakEstimate(
            frequency_hz=float(p.frequency_hz),
            amplitude=_or_nan(p.amplitude),
            prominence=_or_nan(p.prominence),
            snr_db=_or_nan(p.snr_db),
            confidence=_or_nan(p.confidence),
            status=PeakEstimate.STATUS_CONFIRMED if p.confirmed else PeakEstimate.STATUS_TENTATIVE,
        )
        for p in estimate.peaks
    ]
    start_ns = estimate.stamp_ns if estimate.window_start_ns is None else estimate.window_start_ns
    msg.window_start = conversions.ns_to_time(start_ns)
    msg.window_end = conversions.ns_to_time(estimate.window_end_ns)
    msg.window_length_s = estimate.window_length_s
    msg.windows_combined = estimate.windows_combined
    msg.passes_combined = estimate.passes_combined
    return msg


def spectrum_message(estimate: PluginEstimate, channel: str) -> Spectrum | None:
    """The amplitude spectrum an estimate was read from (None if it gave none)."""
    frequency, amplitude = estimate.spectrum_frequency_hz, estimate.spectrum_amplitude
    if frequency is None or amplitude is None or len(frequency) < 2:
        return None
    msg = Spectrum()
    msg.header.stamp = conversions.ns_to_time(estimate.window_end_ns)
    msg.header.frame_id = names.IMU_FRAME
    msg.frequency_start_hz = float(frequency[0])
    msg.frequency_step_hz = float(frequency[1] - frequency[0])
    msg.unit = "m/s^2 (amplitude)"
    msg.channels = [SpectrumChannel(name=channel, power=[float(a) for a in amplitude])]
    return msg


def estimator_defaults(scenario: object, channel: str = "lateral") -> EstimatorConfig:
    """Estimator settings for a scenario and channel: the deck from 0 to its length, and the
    channel's band and windows (``EstimatorConfig.vertical`` for the vertical one)."""
    return EstimatorConfig.for_map(channel, scenario)


#: Topics of the results, per channel: (frequencies, spectrum).
RESULT_TOPICS = {
    "lateral": (names.LATERAL_FREQUENCIES, names.SPECTRUM),
    "vertical": (names.VERTICAL_FREQUENCIES, names.VERTICAL_SPECTRUM),
}


class EstimatorNode(Node):
    """Sliding-window FFT of the IMU's lateral (or vertical) channel while the car is on the
    bridge."""

    def __init__(self) -> None:
        super().__init__("estimator")
        use_sim_time(self)
        scenario = declare_scenario(self, ())
        self.estimator_param = str(
            self.declare_parameter(
                "estimator",
                "estimator",
                ParameterDescriptor(
                    description="the estimator it hosts: a built-in, an installed plug-in "
                    "(vbi estimators) or module:attribute",
                    read_only=True,
                ),
            ).value
        )
        # The channel first: the other settings default to its own.
        declare_config(self, EstimatorConfig(), only=("channel",))
        channel = str(self.get_parameter("channel").value)
        base = estimator_defaults(scenario, channel)  # an unknown channel: ConfigError, exit 2
        if self.estimator_param in plugin.BUILTINS:
            # Then the deck: a deck narrowed by parameters keeps the map's span breaks
            # inside it.
            declare_config(self, base, only=("bridge_start_m", "bridge_end_m"))
            base = base.for_map(
                channel,
                scenario,
                bridge_start_m=self.get_parameter("bridge_start_m").value,
                bridge_end_m=self.get_parameter("bridge_end_m").value,
            )
            declare_config(self, base)
            self.config = config_from_parameters(self, EstimatorConfig, base)
        else:
            self.config = base
        self.result_file = str(
            self.declare_parameter(
                "result_file",
                "",
                ParameterDescriptor(
                    description="write the final estimates and the heard modes here (JSON); "
                    "empty: do not write",
                    read_only=True,
                ),
            ).value
        )
        self.finals: list[dict[str, Any]] = []
        self.modes: list[dict[str, Any]] = []
        self.estimator_name, self.estimator = self._start_estimator(scenario)
        self.failure = ""
        self.estimates_published = 0
        self.finals_made = 0
        self.last_final: PluginEstimate | None = None
        frequencies_topic, spectrum_topic = RESULT_TOPICS[self.config.channel]
        self.estimate_pub = self.create_publisher(
            FrequencyEstimate, frequencies_topic, qos.RELIABLE
        )
        self.spectrum_pub = self.create_publisher(Spectrum, spectrum_topic, qos.RELIABLE)
        self.diagnostics_pub = self.create_publisher(
            DiagnosticArray, names.DIAGNOSTICS, qos.RELIABLE
        )
        self.imu_sub = self.create_subscription(Imu, names.IMU, self._on_imu, qos.SENSOR_LOSSLESS)
        self.odometry_sub = self.create_subscription(
            Odometry, names.ODOMETRY, self._on_odometry, qos.SENSOR_LOSSLESS
        )
        # Every lateral estimator reads the anemometer (vbi launch counts it among the
        # readers the simulator waits for); one that does not compensate the wind ignores it
        # (OnlineEstimator.add_anemometer).
        if self.config.channel == "lateral":
            self.anemometer_sub = self.create_subscription(
                Vector3Stamped, names.VEHICLE_ANEMOMETER, self._on_anemometer, qos.SENSOR_LOSSLESS
            )
        self.create_subscription(ModalFrequencies, names.BRIDGE_MODES, self._on_modes, qos.LATCHED)
        self._resets_seen = 0

    def _start_estimator(self, scenario: Any) -> tuple[str, plugin.Estimator]:
        """The hosted estimator: a built-in with the config, else the plug-in with its
        settings (the parameters given at start that are not the node's own, declared)."""
        name = self.estimator_param
        context = plugin.EstimatorContext(
            channel=self.config.channel,
            bridge_start_m=self.config.bridge_start_m,
            bridge_end_m=self.config.bridge_end_m,
            test_car=scenario.test_car,
            driver=scenario.driver,
            imu=scenario.imu,
            anemometer=scenario.anemometer,
            span_breaks_m=tuple(getattr(scenario, "span_breaks_m", ())),
        )
        if name in plugin.BUILTINS:
            settings: dict[str, Any] = self.config.to_dict()
        else:
            overrides = getattr(self, "_parameter_overrides", {})
            settings = {}
            for key, parameter in overrides.items():
                if key in NODE_PARAMETERS or self.has_parameter(key):
                    continue
                value = self.declare_parameter(
                    key, parameter.value, ParameterDescriptor(read_only=True)
                ).value
                settings[key] = list(value) if isinstance(value, (list, tuple)) else value
        return name, plugin.start(name, context, settings)

    def _on_modes(self, msg: ModalFrequencies) -> None:
        self.modes = modes_dicts(msg)
        self._write_result()

    def _write_result(self) -> None:
        if not self.result_file:
            return
        path = Path(self.result_file)
        tmp = path.with_suffix(path.suffix + ".tmp")
        data = {
            "channel": self.config.channel,
            "final_estimates": self.finals,
            "modes": self.modes,
        }
        tmp.write_text(json.dumps(data, indent=1), encoding="utf-8")
        tmp.replace(path)  # atomic: a reader never sees half a file

    def _on_imu(self, msg: Imu) -> None:
        samples = [conversions.imu_arrays(m) for m in queued(self.imu_sub, msg, _BURST)]
        block = plugin.ImuBlock(
            t_ns=np.array([s[0] for s in samples], dtype=np.int64),
            specific_force_mps2=np.array([s[1] for s in samples], dtype=np.float64),
            angular_velocity_rps=np.array([s[2] for s in samples], dtype=np.float64),
        )
        self._feed(plugin.SensorBlock(end_ns=int(block.t_ns[-1]), imu=block))

    def _on_anemometer(self, msg: Vector3Stamped) -> None:
        samples = [
            conversions.vector3_stamped_arrays(m) for m in queued(self.anemometer_sub, msg, _BURST)
        ]
        block = plugin.AnemometerBlock(
            t_ns=np.array([s[0] for s in samples], dtype=np.int64),
            relative_body_mps=np.array([s[1] for s in samples], dtype=np.float64),
        )
        self._feed(plugin.SensorBlock(end_ns=int(block.t_ns[-1]), anemometer=block))

    def _on_odometry(self, msg: Odometry) -> None:
        samples = list(queued(self.odometry_sub, msg, _BURST))
        block = plugin.OdometryBlock(
            t_ns=np.array([conversions.time_to_ns(m.header.stamp) for m in samples], np.int64),
            x_m=np.array([m.pose.pose.position.x for m in samples], dtype=np.float64),
            speed_mps=np.array([m.twist.twist.linear.x for m in samples], dtype=np.float64),
        )
        self._feed(plugin.SensorBlock(end_ns=int(block.t_ns[-1]), odometry=block))

    def _feed(self, block: plugin.SensorBlock) -> None:
        if self.failure:
            return
        try:
            estimates = plugin.feed(self.estimator_name, self.estimator, block)
        except PluginError as exc:
            self.failure = str(exc)
            self.get_logger().error(f"{self.failure}; estimator stopped")
            self.diagnostics_pub.publish(self._failure_diagnostics(block.end_ns))
            return
        self._publish(estimates)

    def _publish(self, estimates: Sequence[PluginEstimate]) -> None:
        resets = int(getattr(self.estimator, "resets", 0))
        if resets != self._resets_seen:
            self._resets_seen = resets
            self.get_logger().info("time jumped back: estimator reset")
        for estimate in estimates:
            self.estimate_pub.publish(
                estimate_message(estimate, self.config.channel, self.estimator_name)
            )
            spectrum = spectrum_message(estimate, self.config.channel)
            if spectrum is not None:
                self.spectrum_pub.publish(spectrum)
            self.estimates_published += 1
            if estimate.final:
                self.last_final = estimate
                self.finals_made += 1
                self.finals.append(estimate_dict(estimate))
                self._write_result()
                peaks = ", ".join(f"{p.frequency_hz:.4f} Hz" for p in estimate.peaks)
                self.get_logger().info(
                    f"crossing {estimate.pass_index + 1}: {self.config.channel} peaks {peaks}"
                )
            self.diagnostics_pub.publish(self._diagnostics(estimate))

    def _failure_diagnostics(self, stamp_ns: int) -> DiagnosticArray:
        array = DiagnosticArray()
        array.header.stamp = conversions.ns_to_time(stamp_ns)
        array.status = [
            DiagnosticStatus(
                level=DiagnosticStatus.ERROR,
                name=f"{self.get_name()}: {self.config.channel} frequencies",
                message=self.failure,
                hardware_id="test_car_imu",
            )
        ]
        return array

    def _diagnostics(self, estimate: PluginEstimate) -> DiagnosticArray:
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK if estimate.peaks else DiagnosticStatus.WARN,
            name=f"{self.get_name()}: {self.config.channel} frequencies",
            message="peaks found" if estimate.peaks else "no peak in band",
            hardware_id="test_car_imu",
        )
        status.values = [
            KeyValue(key="estimates_published", value=str(self.estimates_published)),
            KeyValue(key="window_length_s", value=f"{estimate.window_length_s:.3f}"),
            KeyValue(key="sample_rate_hz", value=f"{estimate.sample_rate_hz:.3f}"),
            KeyValue(
                key="passes_completed",
                value=str(getattr(self.estimator, "passes_completed", self.finals_made)),
            ),
            KeyValue(key="resets", value=str(getattr(self.estimator, "resets", 0))),
        ]
        array = DiagnosticArray()
        array.header.stamp = conversions.ns_to_time(estimate.window_end_ns)
        array.status = [status]
        return array


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vbi_ros estimator_node``."""
    return run_node(EstimatorNode, args, name="estimator")


if __name__ == "__main__":
    sys.exit(main())
