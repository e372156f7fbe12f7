"""Simulator node: advances the wind/VBI model and publishes the test car's sensors.

The graph's only ``/clock`` source (it runs on wall time itself). Each solver step of
:class:`sim_core.vbi.simulate.CrossingSimulation` needs the wind up to the step's end: the
node takes it from ``/wind/field`` by stamp (the rows the wind node publishes ahead of
``/clock``) and waits while it is late; if no new wind sample comes for ``wind_timeout_s``
of wall time, it stops with a message naming ``/wind/field`` and exit status 1.

At every IMU instant it publishes ``/clock``, then ``/vehicle/imu/data_raw`` (Imu, REP 145:
specific force with gravity, FLU ``imu_link``), stamped as the IMU's driver stamps it (the
true sample time plus drift, latency and jitter, :mod:`sim_core.sensors.clock`; a sample
lost in a gap is not published); every ``odometry_every``-th instant
``/vehicle/odom`` (the pose is ground truth, ``map`` -> ``base_link``, the mass centre: its
static height ``cg_height_m`` above the road plus the bounce; field sensors: the forward
speed is the wheel-speed odometry's, :mod:`sim_core.sensors.odometry`) and ``/tf``
(``map`` -> ``odom``, the identity of a ground-truth simulator, and ``odom`` -> ``base_link``,
the odometry's pose; also at the last IMU instant, so that ``/tf`` spans every IMU instant:
a field stamp runs a latency ahead); at ``gnss_rate_hz``
``/vehicle/gnss/fix`` (WGS84 from :data:`sim_core.geodesy.KPH_DATUM`; field sensors: the
receiver's correlated error, latency and outages of :mod:`sim_core.sensors.gnss`; ideal:
seeded white noise of ``gnss_sigma_m``); at the anemometer's instants ``/vehicle/anemometer``
(Vector3Stamped, the air velocity relative to the head, FLU ``anemometer_link``); latched,
``/bridge/modes`` (the model's modes, ground truth), ``/tf_static`` (``base_link`` ->
``imu_link``, ``gnss_link``, ``anemometer_link``: :func:`vbi_ros.bag.frames.sensor_transforms`)
and ``/vehicle/markers`` (the test car as a box in ``base_link``, :func:`car_box`);
latched, at ``markers_rate_hz`` of sim time, ``/bridge/markers`` (MarkerArray in ``map``: the
deck slab, pylon and stays of the model, the deck axis displaced ``deflection_scale`` times
from the solver's state at that instant, the traffic as boxes; each message holds the whole
scene, so a late viewer gets it all); at 1 Hz of sim time ``/diagnostics``. Pacing:
``real_time_factor`` simulated seconds per wall second, 0 = as fast as possible (then the
messages of a few IMU instants go out together, in their order); it applies live (``vbi param
set /simulator real_time_factor 5.0``: the pace restarts at that instant, in the same range
as at start), while the other parameters are read-only, read once at start. The node starts
only when ``min_*_subscribers`` reliable subscriptions match its topics (best-effort ones, such as
rclpy's time source on ``/clock``, do not count), and the streams are offered reliable
(:data:`vbi_ros.qos.SENSOR_PUBLISHER`), so a recorder or estimator started with it misses
nothing; at the end it waits (up to ``linger_s`` per stream) until they have acknowledged every
sample. The samples are those of ``vbi simulate`` for the same scenario and seed, bit for bit.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from numpy.typing import NDArray
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, NavSatFix
from tf2_msgs.msg import TFMessage
from vbi_interfaces.msg import ModalFrequencies, WindField
from visualization_msgs.msg import MarkerArray

from sim_core.errors import SimCoreError
from sim_core.fe import StructuralModel
from sim_core.geodesy import KPH_DATUM, map_to_geodetic
from sim_core.sensors.gnss import GnssModel
from sim_core.sensors.odometry import WheelSpeedModel
from sim_core.vbi.simulate import CrossingSimulation, VehicleSample
from sim_core.vbi.wind_stream import WindStream
from sim_core.vehicle.config import TestCarConfig
from vbi_ros import conversions, names, qos
from vbi_ros.bag.frames import sensor_transforms
from vbi_ros.nodes.runner import NodeFailure, queued, run_node
from vbi_ros.parameters import declare_ranged, declare_scenario

#: Wall time the node spends stepping before it lets the executor take messages, s.
_SLICE_S = 0.02
#: Most IMU instants whose messages are published together, as fast as possible.
_BURST = 16
#: Most queued /wind/field rows taken in one callback (``runner.queued``).
_WIND_BURST = 1000
#: Default of ``odometry_every``: /vehicle/odom at every n-th IMU sample.
ODOMETRY_EVERY = 4
#: Default of ``gnss_rate_hz``: rate of /vehicle/gnss/fix, Hz.
GNSS_RATE_HZ = 10.0
#: Default of ``gnss_sigma_m``: ideal sensors' horizontal GNSS white noise, m.
GNSS_SIGMA_M = 0.02
#: Default of ``markers_rate_hz``: rate of /bridge/markers (sim time), Hz.
MARKERS_RATE_HZ = 5.0
#: Default of ``deflection_scale``: the drawn deck deflection over the real one.
DEFLECTION_SCALE = 1000.0


def structural_model(sim: CrossingSimulation) -> StructuralModel:
    """The assembled model of ``sim`` (the node's simulations build one from the scenario)."""
    if not isinstance(sim.model, StructuralModel):
        raise NodeFailure(f"bridge model {type(sim.model).__name__} has no nodal geometry")
    return sim.model


def bridge_scene(sim: CrossingSimulation) -> conversions.BridgeScene:
    """The geometry of ``sim``'s bridge for /bridge/markers: the model's deck axis, its pylon
    beams (from the unassembled frame, whose node numbering the model keeps) and its stays."""
    from sim_core.bridges import bridge_frame

    bridge = sim.scenario.bridge
    model = structural_model(sim)
    coords = np.asarray(model.coords, dtype=float)
    frame = bridge_frame(bridge)
    pylon = [
        (b.node_i, b.node_j)
        for b in frame.beams
        if "pylon" in (frame.groups[b.node_i], frame.groups[b.node_j])
    ]
    stays = np.asarray(model.cables.nodes, dtype=int).reshape(-1, 2)
    traffic = sim.scenario.traffic
    return conversions.BridgeScene(
        deck_xyz=coords[model.deck_node_ids()],
        deck_width_m=float(bridge.deck_width_m),
        deck_depth_m=float(bridge.deck_depth_m),
        pylon_segments=coords[np.asarray(pylon, dtype=int).reshape(-1, 2)],
        stay_segments=coords[stays],
        vehicle_size_m=conversions.vehicle_box_m(
            float(traffic.wheelbase_m), float(traffic.track_width_m), float(traffic.cg_height_m)
        ),
    )


def car_box(car: TestCarConfig) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The test car's drawn box for /vehicle/markers: its size (:func:`vbi_ros.conversions.
    vehicle_box_m`) and its centre in ``base_link`` (the mass centre): mid-way between the
    axles (the rear one ``front_axle_share`` of the wheelbase behind the mass centre), its
    bottom on the road."""
    size = conversions.vehicle_box_m(car.wheelbase_m, car.track_width_m, car.cg_height_m)
    rear_m = -car.front_axle_share * car.wheelbase_m
    return size, (rear_m + 0.5 * car.wheelbase_m, 0.0, 0.5 * size[2] - car.cg_height_m)


class SimulatorNode(Node):
    """Runs one crossing of the scenario's test car and publishes its sensors."""

    def __init__(self) -> None:
        super().__init__("simulator")
        self.scenario = declare_scenario(
            self,
            (
                "bridge",
                "wind",
                "test_car",
                "driver",
                "traffic",
                "imu",
                "anemometer",
                "sensors",
                "road",
                "solver",
            ),
        )
        self.real_time_factor = declare_ranged(
            self,
            "real_time_factor",
            1.0,
            "simulated seconds per wall second; 0 = as fast as possible (applied live)",
            0.0,
            1000.0,
            read_only=False,
        )
        self.duration_s = declare_ranged(
            self,
            "duration_s",
            0.0,
            "simulated time [s]; 0 = until the test car has left the deck",
            0.0,
            86400.0,
        )
        self.wind_timeout_s = declare_ranged(
            self,
            "wind_timeout_s",
            20.0,
            "wall time to wait for a late /wind/field sample before giving up [s]",
            0.1,
            3600.0,
        )
        self.odometry_every = declare_ranged(
            self,
            "odometry_every",
            ODOMETRY_EVERY,
            "publish /vehicle/odom at every n-th IMU sample",
            1,
            1000,
        )
        self.gnss_rate_hz = declare_ranged(
            self, "gnss_rate_hz", GNSS_RATE_HZ, "rate of /vehicle/gnss/fix [Hz]", 0.1, 100.0
        )
        self.gnss_sigma_m = declare_ranged(
            self,
            "gnss_sigma_m",
            GNSS_SIGMA_M,
            "ideal sensors: horizontal 1-sigma GNSS white noise [m] (vertical twice it)",
            0.0,
            100.0,
        )
        self.markers_rate_hz = declare_ranged(
            self,
            "markers_rate_hz",
            MARKERS_RATE_HZ,
            "rate of /bridge/markers' deflected deck and traffic, sim time [Hz]",
            0.1,
            100.0,
        )
        self.deflection_scale = declare_ranged(
            self,
            "deflection_scale",
            DEFLECTION_SCALE,
            "drawn deck deflection over the real one on /bridge/markers",
            0.0,
            1e6,
        )
        self.min_imu_subscribers = declare_ranged(
            self,
            "min_imu_subscribers",
            0,
            "start when this many reliable subscriptions match the IMU and the odometry topics",
            0,
            64,
        )
        self.min_gnss_subscribers = declare_ranged(
            self,
            "min_gnss_subscribers",
            0,
            "start when this many reliable ones match the GNSS topic",
            0,
            64,
        )
        self.min_tf_subscribers = declare_ranged(
            self,
            "min_tf_subscribers",
            0,
            "start when this many reliable ones match /tf and /bridge/markers",
            0,
            64,
        )
        self.min_anemometer_subscribers = declare_ranged(
            self,
            "min_anemometer_subscribers",
            0,
            "start when this many reliable ones match /vehicle/anemometer (with the anemometer)",
            0,
            64,
        )
        self.min_clock_subscribers = declare_ranged(
            self,
            "min_clock_subscribers",
            0,
            "start when this many reliable ones match /clock",
            0,
            64,
        )
        self.start_timeout_s = declare_ranged(
            self,
            "start_timeout_s",
            30.0,
            "wall time to wait for the IMU subscribers and the first wind sample [s]",
            0.1,
            3600.0,
        )
        self.linger_s = declare_ranged(
            self,
            "linger_s",
            1.0,
            "wall time the node waits for the last samples to be acknowledged, then stays up [s]",
            0.0,
            60.0,
        )

        self.get_logger().info(f"building the bridge model of scenario {self.scenario.name!r}")
        wind = self.scenario.wind
        self.stream: WindStream | None = None
        if wind.enabled:
            self.stream = WindStream(
                np.sort(np.asarray(wind.stations_m, dtype=float)),
                1.0 / wind.sample_rate_hz,
                mean_speed_mps=wind.mean_speed_mps,
                direction_sign=wind.direction_sign,
                height_m=wind.height_m,
            )
        self.sim = CrossingSimulation(
            self.scenario, duration_s=self.duration_s or None, wind_field=self.stream
        )
        self.gnss_rng = self.scenario.rng("gnss")
        sensors = self.scenario.sensors
        bridge = self.scenario.bridge
        pylons = (bridge.cable_stayed.side_span_m,) if bridge.kind == "cable_stayed" else ()
        self.gnss: GnssModel | None = (
            GnssModel(sensors, self.gnss_rng, self.gnss_rate_hz, pylons) if sensors.field else None
        )
        self.wheel_speed = WheelSpeedModel(sensors, self.scenario.rng("odometry"))
        imu_rate = self.scenario.imu.rate_hz
        self.gnss_every = max(1, round(imu_rate / self.gnss_rate_hz))
        self.markers_every = max(1, round(imu_rate / self.markers_rate_hz))
        self.accel_variance, self.gyro_variance = self.sim.sensors.imu.variances

        self.clock_pub = self.create_publisher(Clock, names.CLOCK, qos.CLOCK)
        self.imu_pub = self.create_publisher(Imu, names.IMU, qos.SENSOR_PUBLISHER)
        self.odom_pub = self.create_publisher(Odometry, names.ODOMETRY, qos.SENSOR_PUBLISHER)
        self.gnss_pub = self.create_publisher(NavSatFix, names.GNSS_FIX, qos.SENSOR_PUBLISHER)
        self.modes_pub = self.create_publisher(ModalFrequencies, names.BRIDGE_MODES, qos.LATCHED)
        self.diagnostics_pub = self.create_publisher(
            DiagnosticArray, names.DIAGNOSTICS, qos.RELIABLE
        )
        self.tf_pub = self.create_publisher(TFMessage, names.TF, qos.SENSOR_PUBLISHER)
        self.tf_static_pub = self.create_publisher(TFMessage, names.TF_STATIC, qos.LATCHED)
        self.anemometer_pub = self.create_publisher(
            Vector3Stamped, names.VEHICLE_ANEMOMETER, qos.SENSOR_PUBLISHER
        )
        self.markers_pub = self.create_publisher(MarkerArray, names.BRIDGE_MARKERS, qos.MARKERS)
        self.car_markers_pub = self.create_publisher(
            MarkerArray, names.VEHICLE_MARKERS, qos.LATCHED
        )
        if self.stream is not None:
            self.wind_sub = self.create_subscription(
                WindField, names.WIND_FIELD, self._on_wind, qos.WIND_FIELD
            )

        freqs, kinds, damping = self.sim.modal_truth()
        self.modes_pub.publish(
            conversions.modal_frequencies_message(0, self.scenario.name, freqs, kinds, damping)
        )
        self.tf_static_pub.publish(
            conversions.tf_static_message(sensor_transforms(self.scenario), 0)
        )
        size, centre = car_box(self.scenario.test_car)
        self.car_markers_pub.publish(
            conversions.marker_array([conversions.car_marker(size, centre)])
        )
        self.scene = bridge_scene(self.sim)
        self._structure = conversions.bridge_structure_markers(self.scene)
        self._model = structural_model(self.sim)
        self._deck_ids = self._model.deck_node_ids()
        self._traffic = [
            lane.group for lane in self.sim.solver.lanes if lane.group not in self.sim.car_groups
        ]
        # The deck displacement of the marker instants, taken when their step ends (a burst
        # publishes its samples a few steps later).
        self._deflections: dict[int, NDArray[np.float64]] = {}
        self._publish_markers(0, np.zeros_like(self.scene.deck_xyz))
        self._last_sample: tuple[int, VehicleSample] | None = None
        self.samples_published = 0
        self._pending: list[VehicleSample] = []
        self.wind_wait_s = 0.0
        self.max_iterations = 0
        self.done = False
        self.exit_status = 0
        self._started = False
        self._created_wall = time.monotonic()
        self._waiting_since: float | None = None
        self._pace_origin: tuple[float, float] | None = None
        self._finished_wall: float | None = None
        self._wall_start = 0.0
        self.create_timer(0.001, self._tick)
        # The pace is the one parameter applied live (rclpy checks its range first).
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self.get_logger().info(
            f"{self.sim.n_steps} steps of {self.sim.dt_s * 1e3:g} ms "
            f"({self.sim.duration_s:g} s), IMU {imu_rate:g} Hz, "
            f"real-time factor {self.real_time_factor:g}"
        )

    # -- wind -------------------------------------------------------------------------------
    def _on_wind(self, first: WindField) -> None:
        # The rows queued behind this one are taken here too, in order: one executor round
        # per burst instead of one per row (each round also runs a stepping slice, which
        # would otherwise use wind faster than it arrives).
        for msg in queued(self.wind_sub, first, _WIND_BURST):
            self._add_wind(msg)

    def _add_wind(self, msg: WindField) -> None:
        stream = self.stream
        assert stream is not None
        t_ns, x, gust_map = conversions.wind_field_arrays(msg)
        if x.shape != stream.x_m.shape or not np.array_equal(x, stream.x_m):
            raise NodeFailure(
                "/wind/field stations differ from this node's scenario: do the wind node and "
                "the simulator run the same scenario?"
            )
        if not math.isclose(msg.mean_speed_mps, stream.mean_speed_mps, rel_tol=1e-9):
            raise NodeFailure(
                f"/wind/field mean speed {msg.mean_speed_mps:g} m/s differs from the "
                f"scenario's {stream.mean_speed_mps:g} m/s"
            )
        index = stream.index_of(t_ns / conversions.NS_PER_S)
        sign = stream.direction_sign
        stream.add(index, sign * gust_map[:, 1], gust_map[:, 0], gust_map[:, 2])

    def _wind_ready(self) -> bool:
        stream = self.stream
        if stream is None:
            return True
        needed = self.sim.wind_needed_until_s
        # One row beyond the last time read, so that interpolation uses the same two rows as
        # a pre-generated field does.
        return stream.last_index >= math.floor(needed / stream.dt_s + 1e-9) + 1

    # -- stepping ---------------------------------------------------------------------------
    def _tick(self) -> None:
        if self.done:
            return
        now = time.monotonic()
        if self._finished_wall is not None:
            if now - self._finished_wall >= self.linger_s:
                self.done = True
            return
        if not self._started and not self._start(now):
            return
        try:
            self._step_until(now + _SLICE_S)
        finally:
            self._publish_pending()

    def _step_until(self, deadline: float) -> None:
        """Step until the wall-clock ``deadline`` (s), the pace, the wind or the end stops it.

        The solver takes a block of steps per call (``CrossingSimulation.advance``, the same
        samples as step by step), up to the next sample that carries markers or diagnostics
        (they report the state at it) and, paced, up to the simulated time the pace asks for.
        As fast as possible, the samples of up to :data:`_BURST` IMU instants are published
        together (the same messages in the same order, a few ms of wall time later), so that
        the subscribers take them in one wake-up instead of one each.
        """
        burst = _BURST if self.real_time_factor == 0.0 else 1
        diagnostics_every = max(1, round(self.scenario.imu.rate_hz))
        while time.monotonic() < deadline:
            if self.sim.done:
                self._finish()
                return
            if self.real_time_factor > 0.0 and self._ahead_of_pace():
                return
            if not self._wind_ready():
                self._wait_for_wind()
                return
            if self._waiting_since is not None:
                self.wind_wait_s += time.monotonic() - self._waiting_since
                self._waiting_since = None
            steps = self._steps_to_report(diagnostics_every)
            if self.real_time_factor > 0.0:
                steps = min(steps, self._steps_to_pace())
            try:
                block = self.sim.advance(steps)
            except SimCoreError as exc:
                raise NodeFailure(f"simulation failed at t = {self.sim.t_s:.3f} s: {exc}") from exc
            self.max_iterations = max(self.max_iterations, int(block.iterations.max()))
            if self.stream is not None:
                self.stream.discard_before(self.sim.t_s)
            for i in range(block.t_s.size):
                self._pending.append(block.sample(i))
                k = self.samples_published + len(self._pending) - 1
                # A block ends at a sample with markers, so the solver's state is this one's.
                if k % self.markers_every == 0:
                    self._deflections[k] = self._deck_displacement()
                # A sample that carries /diagnostics goes out at once: they report the
                # simulation's state at that sample (the block's last).
                if len(self._pending) >= burst or k % diagnostics_every == 0:
                    self._publish_pending()

    def _steps_to_pace(self) -> int:
        """Solver steps (at least one) to the simulated time the pace asks for now."""
        return max(1, math.ceil((self._pace_target_s() - self.sim.t_s) / self.sim.dt_s - 1e-9))

    def _steps_to_report(self, diagnostics_every: int) -> int:
        """Solver steps to the next IMU sample that carries markers or diagnostics (sample k
        falls on step ``k * imu_every``)."""
        every = self.sim.imu_every
        first = self.sim.step_index // every + 1  # the next sample
        ahead = min((-first) % self.markers_every, (-first) % diagnostics_every)
        return (first + ahead) * every - self.sim.step_index

    def _publish_pending(self) -> None:
        pending, self._pending = self._pending, []
        for sample in pending:
            self._publish(sample)

    def _missing_subscribers(self) -> str:
        """The first topic with fewer matched subscriptions than asked for ('' if none)."""
        wanted = (
            (self.imu_pub, names.IMU, self.min_imu_subscribers),
            (self.odom_pub, names.ODOMETRY, self.min_imu_subscribers),
            (self.gnss_pub, names.GNSS_FIX, self.min_gnss_subscribers),
            # The recorders' streams that no estimator reads: a bag has them from the start.
            (self.tf_pub, names.TF, self.min_tf_subscribers),
            (self.markers_pub, names.BRIDGE_MARKERS, self.min_tf_subscribers),
            (
                self.anemometer_pub,
                names.VEHICLE_ANEMOMETER,
                self.min_anemometer_subscribers if self.scenario.anemometer.enabled else 0,
            ),
            (self.clock_pub, names.CLOCK, self.min_clock_subscribers),
        )
        for publisher, topic, count in wanted:
            matched = publisher.get_subscription_count()
            if matched >= count > 0:
                matched = self._reliable_matched(publisher, matched)
            if matched < count:
                return f"only {matched} of {count} subscribers matched {topic}"
        return ""

    def _reliable_matched(self, publisher: Publisher, matched: int) -> int:
        """Matched subscriptions of ``publisher`` that take every sample (reliable ones).

        Best-effort subscriptions (rclpy's time source on /clock in every sim-time node, a
        viewer) match too, but must not start the run before the recorder has subscribed: the
        graph tells them apart by their QoS.
        """
        infos = self.get_subscriptions_info_by_topic(publisher.topic_name)
        best_effort = sum(
            1 for info in infos if info.qos_profile.reliability != ReliabilityPolicy.RELIABLE
        )
        return min(len(infos) - best_effort, matched - best_effort)

    def _start(self, now: float) -> bool:
        missing = self._missing_subscribers()
        if missing or not self._wind_ready_for_start():
            if now - self._created_wall > self.start_timeout_s:
                if missing:
                    raise NodeFailure(f"{missing} within {self.start_timeout_s:g} s")
                raise NodeFailure(
                    f"no sample on {names.WIND_FIELD} within {self.start_timeout_s:g} s: is "
                    "the wind node running?"
                )
            return False
        self._started = True
        self._wall_start = now
        sample = self.sim.initialise()
        self._deflections[0] = self._deck_displacement()
        self._publish(sample)
        self._pace_origin = (now, self.sim.t_s)
        return False

    def _wind_ready_for_start(self) -> bool:
        stream = self.stream
        return stream is None or stream.last_index >= 1

    def _pace_target_s(self) -> float:
        """The simulated time the pace asks for now, s."""
        assert self._pace_origin is not None
        wall0, sim0 = self._pace_origin
        return sim0 + (time.monotonic() - wall0) * self.real_time_factor

    def _on_parameters_set(self, parameters: list[Parameter]) -> None:
        """Apply a live ``real_time_factor``: the pace restarts from here (this wall time,
        this simulated time) at the new factor."""
        for parameter in parameters:
            if parameter.name == "real_time_factor":
                if self._pace_origin is not None:
                    self._pace_origin = (time.monotonic(), self.sim.t_s)
                self.real_time_factor = float(parameter.value)
                self.get_logger().info(
                    f"real-time factor {self.real_time_factor:g} from t = {self.sim.t_s:.3f} s"
                )

    def _ahead_of_pace(self) -> bool:
        return self.sim.t_s >= self._pace_target_s()

    def _wait_for_wind(self) -> None:
        now = time.monotonic()
        if self._waiting_since is None:
            self._waiting_since = now
            return
        if now - self._waiting_since > self.wind_timeout_s:
            needed = self.sim.wind_needed_until_s
            raise NodeFailure(
                f"no {names.WIND_FIELD} sample for t = {needed:.3f} s within "
                f"{self.wind_timeout_s:g} s (latest: {self.stream.covered_until_s:.3f} s): "  # type: ignore[union-attr]
                "is the wind node running?"
            )

    def _finish(self) -> None:
        self._publish_pending()
        if self._last_sample is not None and self._last_sample[0] % self.odometry_every:
            self.tf_pub.publish(
                conversions.odometry_tf_message(self._odometry(*self._last_sample))
            )
        # Reliable streams: wait (up to linger_s per stream) until every subscriber has
        # acknowledged every sample, so that ending the process loses nothing: a sample a busy
        # subscriber missed is sent again only after the writer's next heartbeat. The streams
        # are acknowledged concurrently, so one deadline serves them all; it ends the wait as
        # soon as the last stream is acknowledged.
        streams = (
            self.clock_pub,
            self.imu_pub,
            self.odom_pub,
            self.gnss_pub,
            self.tf_pub,
            self.anemometer_pub,
            self.markers_pub,
        )
        stepped = time.monotonic()
        deadline = stepped + self.linger_s * len(streams)
        for publisher in streams:
            left = max(deadline - time.monotonic(), 0.0)
            publisher.wait_for_all_acked(Duration(seconds=left))
        self._finished_wall = time.monotonic()
        wall = self._finished_wall - self._wall_start
        self._publish_diagnostics(final=True)
        self.get_logger().info(
            f"crossing done: {self.samples_published} IMU samples, {self.sim.duration_s:g} s "
            f"simulated in {wall:.2f} s wall (x{self.sim.duration_s / max(wall, 1e-9):.2f}), "
            f"waited {self.wind_wait_s:.2f} s for wind, "
            f"{self._finished_wall - stepped:.2f} s for acknowledgements"
        )

    # -- publishing -------------------------------------------------------------------------
    def _publish(self, sample: VehicleSample) -> None:
        t_ns = conversions.seconds_to_ns(sample.t_s)
        k = self.samples_published
        self.clock_pub.publish(conversions.clock_message(t_ns))
        if sample.received:  # a sample lost in a gap never reaches the driver
            self.imu_pub.publish(
                conversions.imu_message(
                    sample.stamp_ns,
                    sample.specific_force_mps2,
                    sample.angular_velocity_rps,
                    accel_variance_m2ps4=self.accel_variance,
                    gyro_variance_r2ps2=self.gyro_variance,
                )
            )
        if k % self.odometry_every == 0:
            odometry = self._odometry(k, sample)
            self.odom_pub.publish(odometry)
            self.tf_pub.publish(conversions.odometry_tf_message(odometry))
        if sample.anemometer_mps is not None:
            self.anemometer_pub.publish(
                conversions.vector3_stamped_message(t_ns, sample.anemometer_mps)
            )
        if k % self.gnss_every == 0:
            self._publish_gnss(t_ns, sample)
        deflection = self._deflections.pop(k, None)
        if deflection is not None:
            self._publish_markers(t_ns, deflection)
        self._last_sample = (k, sample)
        self.samples_published += 1
        rate = self.scenario.imu.rate_hz
        if k % max(1, round(rate)) == 0:
            self._publish_diagnostics(final=False)

    def _publish_gnss(self, t_ns: int, sample: VehicleSample) -> None:
        if self.gnss is None:  # ideal: white noise of gnss_sigma_m, stamped at the epoch
            sigma = self.gnss_sigma_m
            noise = self.gnss_rng.normal(0.0, 1.0, 3) * np.array([sigma, sigma, 2.0 * sigma])
            lla = map_to_geodetic(self._mass_centre(sample) + noise, KPH_DATUM)
            self.gnss_pub.publish(
                conversions.navsatfix_message(
                    t_ns, lla, horizontal_sigma_m=sigma, vertical_sigma_m=2.0 * sigma
                )
            )
            return
        fix = self.gnss.fix(t_ns, self._mass_centre(sample))
        if fix is None:  # in the pylon's shade: no fix
            return
        stamp_ns, position = fix
        horizontal, _, vertical = self.gnss.sigma_m
        self.gnss_pub.publish(
            conversions.navsatfix_message(
                stamp_ns,
                map_to_geodetic(position, KPH_DATUM),
                horizontal_sigma_m=float(horizontal),
                vertical_sigma_m=float(vertical),
            )
        )

    def _mass_centre(self, sample: VehicleSample) -> NDArray[np.float64]:
        return conversions.mass_centre_in_map(
            sample.position_m, self.scenario.test_car.cg_height_m
        )

    def _odometry(self, k: int, sample: VehicleSample) -> Odometry:
        velocity = sample.velocity_body_mps
        velocity[0] = self.wheel_speed.speed_mps(float(velocity[0]))
        return conversions.odometry_message(
            conversions.seconds_to_ns(sample.t_s),
            self._mass_centre(sample),
            velocity,
            roll_rad=sample.roll_rad,
            pitch_rad=sample.pitch_rad,
            roll_rate_rps=sample.roll_rate_rps,
            pitch_rate_rps=sample.pitch_rate_rps,
            yaw_rad=sample.yaw_rad,
            yaw_rate_rps=sample.yaw_rate_rps,
        )

    def _deck_displacement(self) -> NDArray[np.float64]:
        """Translations (n_deck, 3) m of the deck-axis nodes in the solver's current state."""
        nodal = self._model.full_displacement(self.sim.bridge.full_displacement())
        return np.array(nodal[self._deck_ids, :3])

    def _publish_markers(self, t_ns: int, deflection: NDArray[np.float64]) -> None:
        t_s = t_ns / conversions.NS_PER_S
        centres = [
            np.column_stack(
                [
                    x,
                    np.full(x.size, group.lane_offset_m),
                    np.full(x.size, 0.5 * self.scene.vehicle_size_m[2]),
                ]
            )
            for group in self._traffic
            for x in [group.positions_m(t_s)]
        ]
        boxes = np.concatenate(centres) if centres else np.zeros((0, 3))
        on_deck = (boxes[:, 0] >= 0.0) & (boxes[:, 0] <= self.sim.deck_length_m)
        stamp = conversions.ns_to_time(t_ns)
        for marker in self._structure:
            marker.header.stamp = stamp
        markers = [
            *self._structure,
            *conversions.deck_deflection_markers(
                self.scene, deflection, self.deflection_scale, t_ns
            ),
            conversions.traffic_marker(self.scene, boxes[on_deck], t_ns),
        ]
        self.markers_pub.publish(conversions.marker_array(markers))

    def _publish_diagnostics(self, *, final: bool) -> None:
        wall = max(time.monotonic() - self._wall_start, 1e-9)
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name=f"{self.get_name()}: crossing",
            message="crossing done" if final else "running",
            hardware_id="vbi_simulator",
        )
        status.values = [
            KeyValue(key="sim_time_s", value=f"{self.sim.t_s:.3f}"),
            KeyValue(key="steps", value=f"{self.sim.step_index}/{self.sim.n_steps}"),
            KeyValue(key="imu_samples", value=str(self.samples_published)),
            KeyValue(key="max_coupling_iterations", value=str(self.max_iterations)),
            KeyValue(key="achieved_real_time_factor", value=f"{self.sim.t_s / wall:.3f}"),
            KeyValue(key="wind_wait_s", value=f"{self.wind_wait_s:.3f}"),
        ]
        array = DiagnosticArray()
        array.header.stamp = conversions.ns_to_time(conversions.seconds_to_ns(self.sim.t_s))
        array.status = [status]
        self.diagnostics_pub.publish(array)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vbi_ros simulator_node``."""
    return run_node(SimulatorNode, args, name="simulator")


if __name__ == "__main__":
    sys.exit(main())
