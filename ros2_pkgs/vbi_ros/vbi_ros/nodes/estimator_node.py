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
A jump back in time (a looping replay) resets it. With ``result_file`` set, it writes there (JSON)
every final estimate (one per crossing) and the modes it heard on ``/bridge/modes``, which
``vbi launch`` prints next to each other at the end of a run. Its parameters are read-only
(a live ``vbi param set`` is refused, with that reason): ``channel`` chooses the topics it
subscribes and publishes, and ``window_s`` and ``hop_s`` fix the frequency resolution of
every window's spectrum and the windows that a crossing's average combines, so a change in
the middle of a crossing would average spectra of different resolutions; set them at start.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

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

from sim_core.identify.tracker import Estimate, EstimatorConfig, OnlineEstimator
from vbi_ros import conversions, names, qos
from vbi_ros.nodes.runner import queued, run_node, use_sim_time
from vbi_ros.parameters import config_from_parameters, declare_config, declare_scenario
from vbi_ros.results import estimate_dict, modes_dicts

METHOD = "hann-fft-zeropad-logparabolic"


def method_name(config: EstimatorConfig) -> str:
    """The ``method`` field of the estimates: window, or Welch with or without the car
    removed (the contact-point response)."""
    if config.method == "window":
        return METHOD
    removed = "contact-point-" if config.removes_vehicle else ""
    wind = "wind-compensated-" if config.compensates_wind else ""
    return "welch-" + removed + wind + METHOD


#: Most queued messages of one stream taken in one callback (``runner.queued``).
_BURST = 64


def estimate_message(estimate: Estimate, channel: str, method: str = METHOD) -> FrequencyEstimate:
    """The FrequencyEstimate of one estimate."""
    msg = FrequencyEstimate()
    msg.header.stamp = conversions.ns_to_time(estimate.window_end_ns)
    msg.header.frame_id = names.IMU_FRAME
    msg.channel = channel
    msg.method = method + ("-final" if estimate.final else "")
    msg.peaks = [
        PeakEstimate(
            frequency_hz=p.frequency_hz,
            amplitude=p.amplitude,
            prominence=p.prominence,
            snr_db=p.snr_db,
            confidence=p.confidence,
            status=PeakEstimate.STATUS_CONFIRMED if p.confirmed else PeakEstimate.STATUS_TENTATIVE,
        )
        for p in estimate.peaks
    ]
    msg.window_start = conversions.ns_to_time(estimate.window_start_ns)
    msg.window_end = conversions.ns_to_time(estimate.window_end_ns)
    msg.window_length_s = estimate.window_length_s
    msg.windows_combined = estimate.windows_combined
    msg.passes_combined = estimate.passes_combined
    return msg


def spectrum_message(estimate: Estimate, channel: str) -> Spectrum:
    """The amplitude spectrum an estimate was read from."""
    spectrum = estimate.spectrum
    msg = Spectrum()
    msg.header.stamp = conversions.ns_to_time(estimate.window_end_ns)
    msg.header.frame_id = names.IMU_FRAME
    msg.frequency_start_hz = float(spectrum.frequency_hz[0])
    msg.frequency_step_hz = float(spectrum.frequency_hz[1] - spectrum.frequency_hz[0])
    msg.unit = "m/s^2 (amplitude)"
    msg.channels = [SpectrumChannel(name=channel, power=spectrum.amplitude.tolist())]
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
        # The channel first: the other settings default to its own.
        declare_config(self, EstimatorConfig(), only=("channel",))
        channel = str(self.get_parameter("channel").value)
        base = estimator_defaults(scenario, channel)  # an unknown channel: ConfigError, exit 2
        # Then the deck: a deck narrowed by parameters keeps the map's span breaks inside it.
        declare_config(self, base, only=("bridge_start_m", "bridge_end_m"))
        base = base.for_map(
            channel,
            scenario,
            bridge_start_m=self.get_parameter("bridge_start_m").value,
            bridge_end_m=self.get_parameter("bridge_end_m").value,
        )
        declare_config(self, base)
        self.config = config_from_parameters(self, EstimatorConfig, base)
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
        # The car's model (from the scenario) when the config removes it.
        self.estimator = OnlineEstimator.for_scenario(self.config, scenario)
        self.estimates_published = 0
        self.last_final: Estimate | None = None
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
        if self.config.compensates_wind:
            self.anemometer_sub = self.create_subscription(
                Vector3Stamped, names.VEHICLE_ANEMOMETER, self._on_anemometer, qos.SENSOR_LOSSLESS
            )
        self.create_subscription(ModalFrequencies, names.BRIDGE_MODES, self._on_modes, qos.LATCHED)
        self._resets_seen = 0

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
        for sample in queued(self.imu_sub, msg, _BURST):
            t_ns, force, rate = conversions.imu_arrays(sample)
            self._publish(self.estimator.add_imu(t_ns, force, rate))

    def _on_anemometer(self, msg: Vector3Stamped) -> None:
        for sample in queued(self.anemometer_sub, msg, _BURST):
            self._publish(
                self.estimator.add_anemometer(*conversions.vector3_stamped_arrays(sample))
            )

    def _on_odometry(self, msg: Odometry) -> None:
        for sample in queued(self.odometry_sub, msg, _BURST):
            t_ns = conversions.time_to_ns(sample.header.stamp)
            self._publish(self.estimator.add_odometry(t_ns, sample.pose.pose.position.x))

    def _publish(self, estimates: list[Estimate]) -> None:
        if self.estimator.resets != self._resets_seen:
            self._resets_seen = self.estimator.resets
            self.get_logger().info("time jumped back: estimator reset")
        for estimate in estimates:
            self.estimate_pub.publish(
                estimate_message(estimate, self.config.channel, method_name(self.config))
            )
            self.spectrum_pub.publish(spectrum_message(estimate, self.config.channel))
            self.estimates_published += 1
            if estimate.final:
                self.last_final = estimate
                self.finals.append(estimate_dict(estimate))
                self._write_result()
                peaks = ", ".join(f"{p.frequency_hz:.4f} Hz" for p in estimate.peaks)
                self.get_logger().info(
                    f"crossing {estimate.pass_index + 1}: {self.config.channel} peaks {peaks}"
                )
            self.diagnostics_pub.publish(self._diagnostics(estimate))

    def _diagnostics(self, estimate: Estimate) -> DiagnosticArray:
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
            KeyValue(key="passes_completed", value=str(self.estimator.passes_completed)),
            KeyValue(key="resets", value=str(self.estimator.resets)),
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
