"""One offline crossing of the test car over the bridge (``vbi simulate``).

Builds, from a scenario: the bridge model (``sim_core.bridges``), the wind field and its
loads (``sim_core.wind``), the road profiles of the test car's and the traffic's lanes
(``sim_core.road``), the test car, the traffic stream and the IMU (``sim_core.vehicle``),
then runs :class:`~sim_core.vbi.coupling.CoupledSolver` until the test car has left the
deck (or for ``solver.duration_s``) and records the test car at the IMU rate.
:class:`CrossingSimulation` is the stepping form that the ROS simulator node drives;
:func:`run_crossing` runs it to the end.

With ``test_car.passes`` > 1 the car crosses several times (:mod:`sim_core.vehicle.passes`),
one vehicle group per pass, all stepped together.

Random streams (``Scenario.rng(name)``): ``"wind"``, ``"road.test_car"``,
``"road.test_car.return"`` (the mirrored lane of return passes), ``"road.traffic"``,
``"imu"``; the same seed gives the same output bit for bit. The IMU noise is drawn sample by
sample (accelerometer, then gyro), so a live run that stops early holds exactly the first
samples of the offline run.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim_core.identify.spectrum import amplitude_spectrum, find_peaks_in_band
from sim_core.road.roughness import RoadProfile
from sim_core.vbi.bridge import BridgeSubsystem, ContactProbe, DeckModel
from sim_core.vbi.budget import check_crossing_memory
from sim_core.vbi.coupling import CoupledSolver, VehicleLane
from sim_core.vbi.errors import VbiError
from sim_core.vbi.loads import NoVehicleLoad, VehicleLoad
from sim_core.vehicle.anemometer import AnemometerModel
from sim_core.vehicle.config import TestCarConfig, TrafficConfig
from sim_core.vehicle.imu import ImuModel
from sim_core.vehicle.model import DIRECTION_Y, DIRECTION_Z, VehicleGroup, VehicleModel
from sim_core.vehicle.passes import Pass, pass_at, passes_end_s, scenario_passes

ProgressCallback = Callable[[float, float, str], None]

#: Margin of road profile beyond the first and last wheel, m.
_ROAD_MARGIN_M = 5.0


@dataclass(frozen=True)
class CrossingResult:
    """The test car's record of one crossing, at the IMU rate (K samples).

    Attributes:
        t_s: (K,) s.
        x_m: mass-centre station (K,) m (off the deck below 0 or beyond L).
        on_bridge: (K,) the mass centre is on the deck, 0 <= x <= L.
        acc_lateral_mps2, acc_vertical_mps2: body-y and body-z kinematic acceleration of
            the IMU mount, without gravity and noise (K,).
        imu_specific_force_mps2, imu_angular_velocity_rps: IMU outputs (K, 3), FLU.
        u_vehicle_m: body vertical displacement at the mass centre from its static state
            (K,) m.
        u_contact_m: deck vertical displacement under the first wheel (K,) m.
        u_contact_lateral_m: deck lateral displacement under the front axle (K,) m (zero
            for a model without lateral suspension).
        deck_lateral_m, deck_vertical_m: ground truth, the deck's displacement (K,) m in map
            axes (y left, z up) at the front axle's contact on the lane centre line, for
            every car model (see :meth:`CrossingSimulation.deck_motion_m`).
        anemometer_t_s, anemometer_mps: the roof anemometer's readings (M,) s and (M, 3)
            m/s, the air velocity relative to its head in body FLU
            (:mod:`sim_core.vehicle.anemometer`); empty when it is disabled.
        iterations: vehicle solves per time step (n_steps,).
        pass_index: the pass each sample was recorded from (K,) (see
            ``sim_core.vehicle.passes``; all 0 for one pass).
        car_speed_mps: the test car's speed at each sample (K,) m/s (``speed_mps`` at
            all of them without a driver, ``sim_core.vehicle.driver``).
        modal_frequencies_hz, modal_kinds: the bridge model's modes (for comparison).
        deck_length_m: L. speed_mps: the test car's set speed. wall_s: wall time of the
            run.
    """

    t_s: NDArray[np.float64]
    x_m: NDArray[np.float64]
    on_bridge: NDArray[np.bool_]
    acc_lateral_mps2: NDArray[np.float64]
    acc_vertical_mps2: NDArray[np.float64]
    imu_specific_force_mps2: NDArray[np.float64]
    imu_angular_velocity_rps: NDArray[np.float64]
    u_vehicle_m: NDArray[np.float64]
    u_contact_m: NDArray[np.float64]
    u_contact_lateral_m: NDArray[np.float64]
    deck_lateral_m: NDArray[np.float64]
    deck_vertical_m: NDArray[np.float64]
    anemometer_t_s: NDArray[np.float64]
    anemometer_mps: NDArray[np.float64]
    iterations: NDArray[np.int64]
    pass_index: NDArray[np.int64]
    car_speed_mps: NDArray[np.float64]
    modal_frequencies_hz: NDArray[np.float64]
    modal_kinds: tuple[str, ...]
    deck_length_m: float
    speed_mps: float
    wall_s: float
    info: dict[str, Any] = field(default_factory=dict)

    def arrays(self, *, with_displacements: bool) -> dict[str, NDArray[Any]]:
        """The ``vehicle.npz`` keys (SI units): always the deck's ground truth
        ``deck_lateral_m``/``deck_vertical_m``; the eq. 3 displacements only if asked
        (yang2004)."""
        out: dict[str, NDArray[Any]] = {
            "t_s": self.t_s,
            "x_m": self.x_m,
            "on_bridge": self.on_bridge,
            "acc_lateral_mps2": self.acc_lateral_mps2,
            "acc_vertical_mps2": self.acc_vertical_mps2,
            "imu_specific_force_mps2": self.imu_specific_force_mps2,
            "imu_angular_velocity_rps": self.imu_angular_velocity_rps,
            "pass_index": self.pass_index,
            "car_speed_mps": self.car_speed_mps,
            "deck_lateral_m": self.deck_lateral_m,
            "deck_vertical_m": self.deck_vertical_m,
            "anemometer_t_s": self.anemometer_t_s,
            "anemometer_mps": self.anemometer_mps,
        }
        if with_displacements:
            out["u_vehicle_m"] = self.u_vehicle_m
            out["u_contact_m"] = self.u_contact_m
        return out


#: Steps of a driven car's kinematics tabulated at once for its samples.
_DRIVEN_STEPS = 400


@dataclass(frozen=True)
class TrafficStream:
    """The traffic vehicles a run steps: their mass-centre stations at t = 0 (m) and, when
    the run is long, the ring of stations their slots go round (``loop_m`` > 0; see
    :class:`~sim_core.vehicle.model.VehicleGroup`)."""

    starts_m: NDArray[np.float64]
    loop_m: float
    loop_start_m: float


def traffic_stream(
    traffic: TrafficConfig, deck_length_m: float, duration_s: float
) -> TrafficStream:
    """The vehicles of the stream that meet the deck in the run, in as few slots as needed.

    The stream is ``phase + j * spacing + v t`` for all integers j. A vehicle matters from
    ``approach_s`` before it reaches the deck until its wheels have left it: stations
    ``[-v approach_s - wheelbase, L + wheelbase)``. If every vehicle whose wheels are on
    [0, L] at some time in [0, duration] fits in the N slots of that window (rounded up to
    whole spacings), they are all stepped from t = 0 and no slot is reused; otherwise the N
    slots form a ring of N spacings ending at ``L + wheelbase``, and a vehicle driving out
    of its far end is replaced by the stream's next one at its near end (at rest, in
    static equilibrium). Either way the vehicles on and near the deck are the stream's at
    every instant; the ring bounds the work of a long run (the 160 vehicles of a ten-pass
    KPH run become 23).
    """
    spacing = traffic.spacing_m
    reach = traffic.wheelbase_m
    high = deck_length_m + reach  # past it, the rear wheels have left the deck
    everyone_low = -traffic.speed_mps * duration_s - reach  # must reach the deck by the end
    slots = int(np.ceil((traffic.speed_mps * traffic.approach_s + reach + high) / spacing))
    j_max = int(np.floor((high - traffic.phase_m) / spacing))
    j_min = int(np.ceil((everyone_low - traffic.phase_m) / spacing))
    if j_max - j_min + 1 <= slots:
        starts = traffic.phase_m + spacing * np.arange(j_min, j_max + 1, dtype=np.float64)
        return TrafficStream(starts, 0.0, 0.0)
    loop_m = slots * spacing
    loop_start_m = high - loop_m
    # the stream's vehicles in [loop_start, high) at t = 0
    j_first = int(np.ceil((loop_start_m - traffic.phase_m) / spacing))
    starts = traffic.phase_m + spacing * np.arange(j_first, j_first + slots, dtype=np.float64)
    return TrafficStream(starts, loop_m, loop_start_m)


def wind_generator(scenario: Any) -> Any:
    """The scenario's seeded wind generator (stream ``"wind"``), or None in calm air.

    The ROS wind node builds the same generator, so that a live run and an offline run
    see the same field.
    """
    if not scenario.wind.enabled:
        return None
    from sim_core.wind.field import SpectralWindGenerator

    return SpectralWindGenerator(scenario.wind, scenario.rng("wind"))


def _wind_loads(
    scenario: Any, model: DeckModel, duration_s: float, field_: Any | None
) -> tuple[Any, VehicleLoad, VehicleLoad]:
    """Deck load and the two vehicle loads of the scenario's wind (None if calm).

    ``field_`` is anything with ``sample(t, x)`` and ``velocity_map(t, x)`` (a
    :class:`~sim_core.wind.field.SampledWindField` or a
    :class:`~sim_core.vbi.wind_stream.WindStream`); None generates the scenario's field
    over ``duration_s``.
    """
    wind = scenario.wind
    if not wind.enabled:
        return None, NoVehicleLoad(), NoVehicleLoad()
    from sim_core.vbi.wind_loads import FieldDeckLoad, FieldVehicleLoad

    if field_ is None:
        generator = wind_generator(scenario)
        step = generator.dt_s
        field_ = generator.generate(0.0, (np.ceil(duration_s / step) + 2) * step)
    nodes = model.deck_nodes()
    deck = FieldDeckLoad(field_, wind, np.asarray(nodes.x_m), np.asarray(nodes.length_m))
    car = FieldVehicleLoad(field_, wind.test_car, wind.air_density_kgpm3)
    traffic = FieldVehicleLoad(field_, wind.traffic, wind.air_density_kgpm3)
    return deck, car, traffic


@dataclass(frozen=True)
class VehicleSample:
    """The test car at one IMU instant (what the simulator node publishes).

    Attributes:
        t_s: time, s. x_m: mass-centre station along the deck axis (map x), m.
        on_bridge: the mass centre is on the deck, 0 <= x <= L.
        speed_mps: forward speed, m/s.
        position_m: mass centre in ``map`` (x, lane offset + sway along map y, bounce from
            the static state), m; the deck's design line is z = 0.
        velocity_mps: its rate in ``map``, m/s (:attr:`velocity_body_mps` in FLU).
        roll_rad, pitch_rad: body attitude (yaw: :attr:`yaw_rad`, 0 or pi), rad.
        roll_rate_rps, pitch_rate_rps: their rates (noise-free), rad/s.
        acceleration_mps2: kinematic acceleration of the IMU mount (3,) FLU, no gravity.
        specific_force_mps2, angular_velocity_rps: IMU outputs (3,) FLU, with noise, bias
            and gravity (REP 145).
        iterations: vehicle solves of the last step (0 at t = 0).
        heading: +1 driving toward map +x, -1 toward -x (a return pass).
        pass_index: the pass recorded (``sim_core.vehicle.passes``).
        anemometer_mps: the roof anemometer's reading (3,) m/s, body FLU
            (:mod:`sim_core.vehicle.anemometer`), at its instants; None at the others.
    """

    t_s: float
    x_m: float
    on_bridge: bool
    speed_mps: float
    position_m: NDArray[np.float64]
    velocity_mps: NDArray[np.float64]
    roll_rad: float
    pitch_rad: float
    roll_rate_rps: float
    pitch_rate_rps: float
    acceleration_mps2: NDArray[np.float64]
    specific_force_mps2: NDArray[np.float64]
    angular_velocity_rps: NDArray[np.float64]
    iterations: int
    heading: int = 1
    pass_index: int = 0
    anemometer_mps: NDArray[np.float64] | None = None

    @property
    def yaw_rad(self) -> float:
        """Heading of the body x axis in ``map`` (0 toward +x, pi toward -x), rad."""
        return 0.0 if self.heading > 0 else math.pi

    @property
    def velocity_body_mps(self) -> NDArray[np.float64]:
        """:attr:`velocity_mps` in FLU ``base_link`` axes (small angles), m/s."""
        return np.array(
            [
                self.heading * self.velocity_mps[0],
                self.heading * self.velocity_mps[1],
                self.velocity_mps[2],
            ]
        )


class CrossingSimulation:
    """One crossing of the scenario's test car, advanced step by step.

    Used by :func:`run_crossing` (offline) and by the ROS simulator node, so that both
    produce the same samples bit for bit: the same solver steps, and the IMU noise drawn
    sample by sample in the same order.

    Args:
        scenario: a :class:`sim_core.scenario.Scenario`.
        model: the bridge model; default ``sim_core.bridges.build_bridge(scenario.bridge)``.
        duration_s: overrides ``scenario.solver.duration_s``; 0 or None with a zero config
            value means "until the test car has left the deck".
        wind_field: where the wind comes from (``sample``/``velocity_map`` by time and
            station); default: the scenario's field generated up front. The simulator node
            passes a :class:`~sim_core.vbi.wind_stream.WindStream` fed from ``/wind/field``
            and checks :attr:`wind_needed_until_s` before each :meth:`step`.

    Raises:
        VbiError: if the IMU rate does not divide the solver rate.
    """

    def __init__(
        self,
        scenario: Any,
        *,
        model: DeckModel | None = None,
        duration_s: float | None = None,
        wind_field: Any | None = None,
    ) -> None:
        solver_cfg = scenario.solver
        if model is None:
            from sim_core.bridges import build_bridge

            model = build_bridge(scenario.bridge)
        self.scenario = scenario
        self.model = model
        self.deck_length_m = float(model.deck_length_m)
        car_cfg: TestCarConfig = scenario.test_car
        self.passes = scenario_passes(scenario, self.deck_length_m)
        duration = duration_s if duration_s else solver_cfg.duration_s
        if not duration:
            duration = passes_end_s(self.passes, car_cfg, self.deck_length_m)
        self.dt_s = float(solver_cfg.dt_s)
        self.n_steps = int(np.ceil(duration / self.dt_s - 1e-9))
        self.duration_s = self.n_steps * self.dt_s
        ratio = 1.0 / (scenario.imu.rate_hz * self.dt_s)
        self.imu_every = round(ratio)
        if self.imu_every < 1 or abs(ratio - self.imu_every) > 1e-9 * ratio:
            raise VbiError(
                f"imu.rate_hz = {scenario.imu.rate_hz} Hz must divide 1 / solver.dt_s = "
                f"{1.0 / self.dt_s:g} Hz"
            )
        deck_load, car_wind, traffic_wind = _wind_loads(
            scenario, model, self.duration_s, wind_field
        )
        #: The wind at the test car (None in calm air), read by the anemometer.
        self._car_field = getattr(car_wind, "field", None)
        self.bridge = BridgeSubsystem(model, solver_cfg)
        self.car_model = VehicleModel.from_config(car_cfg)
        self.speed_mps = float(car_cfg.speed_mps)
        # One straight drive per pass (sim_core.vehicle.passes), stepped all the time; the
        # passes of one heading share a lane (and its road: "road.test_car", or
        # "road.test_car.return" for the mirrored lane of return passes) and are the
        # vehicles of one group, stepped together.
        self.car_groups: list[VehicleGroup] = []
        # pass -> (group, vehicle in it, its first contact in the solver's contact vector)
        self._slot: dict[int, tuple[int, int, int]] = {}
        lanes = []
        for heading, stream in ((1, "road.test_car"), (-1, "road.test_car.return")):
            mine = [p for p in self.passes if p.heading == heading]
            if not mine:
                continue
            group = VehicleGroup(
                self.car_model,
                start_x_m=np.array([p.start_x_m for p in mine]),
                speed_mps=car_cfg.speed_mps,
                lane_offset_m=mine[0].lane_offset_m,
                dt_s=self.dt_s,
                heading=heading,
                drives=None if mine[0].drive is None else [p.drive for p in mine],  # type: ignore[misc]
            )
            first = sum(g.n_contacts for g in self.car_groups)
            n_e = self.car_model.n_elements
            for k, p in enumerate(mine):
                self._slot[p.index] = (len(self.car_groups), k, first + k * n_e)
            self.car_groups.append(group)
            road = _road_for(scenario, stream, [group], self.duration_s)
            lanes.append(VehicleLane(group, road, car_wind))
        traffic_cfg: TrafficConfig = scenario.traffic
        self.n_traffic_vehicles = 0
        if traffic_cfg.enabled:
            ring = traffic_stream(traffic_cfg, self.deck_length_m, self.duration_s)
            if ring.starts_m.size:
                group = VehicleGroup(
                    VehicleModel.from_config(traffic_cfg),
                    start_x_m=ring.starts_m,
                    speed_mps=traffic_cfg.speed_mps,
                    lane_offset_m=traffic_cfg.lane_offset_m,
                    dt_s=self.dt_s,
                    loop_m=ring.loop_m,
                    loop_start_m=ring.loop_start_m,
                )
                self.n_traffic_vehicles = int(ring.starts_m.size)
                lanes.append(
                    VehicleLane(
                        group,
                        _road_for(scenario, "road.traffic", [group], self.duration_s),
                        traffic_wind,
                    )
                )
        self.solver = CoupledSolver(
            self.bridge,
            lanes,
            solver_cfg,
            deck_load=deck_load,
            last_index=self.n_steps,
            block_steps=solver_cfg.input_block_steps,
        )
        self.imu = ImuModel(scenario.imu, scenario.rng("imu"))
        anemometer_cfg = getattr(scenario, "anemometer", None)
        self.anemometer: AnemometerModel | None = None
        self.anemometer_every = 0  # steps between anemometer readings
        if anemometer_cfg is not None and anemometer_cfg.enabled:
            per_imu = scenario.imu.rate_hz / anemometer_cfg.rate_hz
            if per_imu < 1.0 - 1e-9 or abs(per_imu - round(per_imu)) > 1e-9 * per_imu:
                raise VbiError(
                    f"anemometer.rate_hz = {anemometer_cfg.rate_hz:g} Hz must divide "
                    f"imu.rate_hz = {scenario.imu.rate_hz:g} Hz"
                )
            self.anemometer = AnemometerModel(anemometer_cfg, scenario.rng("anemometer"))
            self.anemometer_every = round(per_imu) * self.imu_every
        # point_motion is linear in q: its (n_dof, 3) map of the IMU mount, built once.
        self._mount_map = self.car_model.point_motion(
            np.eye(self.car_model.n_dof), self.imu.mount_m
        )
        names_ = self.car_model.dof_names
        self._sway = names_.index("y") if "y" in names_ else -1
        self._bounce = names_.index("z")
        self._first_vertical = int(np.flatnonzero(self.car_model.direction == DIRECTION_Z)[0])
        lateral = np.flatnonzero(self.car_model.direction == DIRECTION_Y)
        self._first_lateral = int(lateral[0]) if lateral.size else -1
        self._front_m = float(np.max(self.car_model.x_offset_m))
        self._deck_probes: dict[int, ContactProbe] = {}  # car group -> its lane's probe
        # car group -> (first step, stations, speeds, accelerations) of a driven group
        self._driven_table: dict[int, tuple[int, Any]] = {}
        self.step_index = 0
        self.initialised = False
        self.last_iterations = 0

    @property
    def t_s(self) -> float:
        """Simulated time, s."""
        return self.step_index * self.dt_s

    @property
    def done(self) -> bool:
        """All steps taken."""
        return self.step_index >= self.n_steps

    @property
    def wind_needed_until_s(self) -> float:
        """Latest wind time the next :meth:`step` (or :meth:`initialise`) reads, s."""
        if not self.initialised:
            return 0.0
        return (self.step_index + 1) * self.dt_s

    def initialise(self) -> VehicleSample:
        """Static equilibrium at t = 0 (see ``SolverConfig.initial_state``); first sample."""
        self.solver.initialise()
        self.initialised = True
        return self._sample()

    def step(self) -> VehicleSample | None:
        """Advance one solver step; the IMU sample when the step ends on an IMU instant.

        Raises:
            CouplingError: if the bridge-vehicle iteration does not converge.
            VbiError: if called after the last step.
        """
        if not self.initialised:
            raise VbiError("CrossingSimulation.step() before initialise()")
        if self.done:
            raise VbiError(f"the crossing has ended at t = {self.duration_s:g} s")
        report = self.solver.step()
        self.step_index += 1
        self.last_iterations = report.iterations
        if self.step_index % self.imu_every == 0:
            return self._sample()
        return None

    @property
    def current_pass(self) -> Pass:
        """The pass recorded at the current time (``sim_core.vehicle.passes``)."""
        return pass_at(self.passes, self.t_s)

    def contact_displacement_m(self) -> tuple[float, float]:
        """Deck displacement under the current pass's first wheel, vertical and lateral
        (body y; 0 if none), m."""
        contact = self.solver.contact_displacement()
        offset = self._slot[self.current_pass.index][2]
        lateral = contact[offset + self._first_lateral] if self._first_lateral >= 0 else 0.0
        return float(contact[offset + self._first_vertical]), float(lateral)

    def deck_motion_m(self) -> tuple[float, float]:
        """Deck displacement (lateral along map y, vertical along map z), m, at the current
        pass's front-axle contact: the front axle's station on the lane centre line.

        Read from the solver's contact table, i.e. the deck motion the wheels ride on (for
        the two-axle car the vertical is the mean of the front wheels', the lateral that of
        the front lateral contact in map axes), for any car model, with or without lateral
        suspension; zero while the axle is off the deck (rigid road); no road profile, no
        noise.
        """
        group, vehicle, _ = self._slot[self.current_pass.index]
        car = self.car_groups[group]
        probe = self._deck_probes.get(group)
        if probe is None:
            probe = self._deck_probes[group] = self.solver.table.probe(
                np.full(2, car.lane_offset_m), np.array([1, 2], dtype=np.intp)
            )
        if car.drives is None:
            station = float(car.positions_m(self.t_s)[vehicle])
        else:
            station = self._driven(group)[0][vehicle]
        x = station + car.heading * self._front_m
        lateral, vertical = probe.displacements(np.full(2, x), self.bridge.state.u)
        return float(lateral), float(vertical)

    def _driven(
        self, group: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Stations, speeds and forward accelerations (n_veh,) of a driven car group at the
        current step, from a table of the next ``_DRIVEN_STEPS`` steps (evaluating the
        drives step by step would cost more than the step)."""
        first, table = self._driven_table.get(group, (-1, None))
        row = self.step_index - first
        if table is None or not 0 <= row < table[0].shape[0]:
            car = self.car_groups[group]
            times: NDArray[np.float64] = (
                self.step_index + np.arange(_DRIVEN_STEPS, dtype=np.float64)
            ) * self.dt_s
            table = (car.positions_m(times), car.speeds_mps(times), car.accelerations_mps2(times))
            self._driven_table[group] = (self.step_index, table)
            row = 0
        return table[0][row], table[1][row], table[2][row]

    def _sample(self) -> VehicleSample:
        current = self.current_pass
        group, vehicle, _ = self._slot[current.index]
        car = self.car_groups[group]
        state = car.state
        q, v, a = state.q[vehicle], state.v[vehicle], state.a[vehicle]
        acc = a[None, :] @ self._mount_map
        roll, pitch = (float(x) for x in self.car_model.tilt(q))
        roll_rate, pitch_rate = (float(x) for x in self.car_model.tilt(v))
        t = self.t_s
        if car.drives is None:
            x = float(car.start_x_m[vehicle] + car.velocity_mps * t)
            speed = self.speed_mps
        else:  # a driver: its speed, and the forward acceleration the IMU feels
            stations, speeds, accelerations = self._driven(group)
            x, speed = float(stations[vehicle]), float(speeds[vehicle])
            acc[0, 0] += accelerations[vehicle]
        imu = self.imu.measure(acc, roll, pitch, roll_rate, pitch_rate)
        sway = float(q[self._sway]) if self._sway >= 0 else 0.0
        sway_rate = float(v[self._sway]) if self._sway >= 0 else 0.0
        h = car.heading
        anemometer = None
        if self.anemometer is not None and self.step_index % self.anemometer_every == 0:
            wind = (
                np.zeros(3)
                if self._car_field is None
                else np.asarray(self._car_field.velocity_map(np.array([t]), np.array([x])))[0]
            )
            relative = self.anemometer.relative_air_velocity(
                wind,
                h,
                np.array([speed, sway_rate, float(v[self._bounce])]),
                roll,
                pitch,
                roll_rate,
                pitch_rate,
            )
            anemometer = self.anemometer.measure(relative)
        return VehicleSample(
            t_s=t,
            x_m=x,
            on_bridge=bool(0.0 <= x <= self.deck_length_m),
            speed_mps=speed,
            position_m=np.array([x, current.lane_offset_m + h * sway, float(q[self._bounce])]),
            velocity_mps=np.array([h * speed, h * sway_rate, float(v[self._bounce])]),
            roll_rad=roll,
            pitch_rad=pitch,
            roll_rate_rps=roll_rate,
            pitch_rate_rps=pitch_rate,
            acceleration_mps2=acc[0],
            specific_force_mps2=imu.specific_force_mps2[0],
            angular_velocity_rps=imu.angular_velocity_rps[0],
            iterations=self.last_iterations,
            heading=h,
            pass_index=current.index,
            anemometer_mps=anemometer,
        )

    def modal_truth(self) -> tuple[NDArray[np.float64], tuple[str, ...], NDArray[np.float64]]:
        """The bridge model's first ``solver.n_modes`` modes: frequencies (Hz), kinds and
        damping ratios (the ground truth published on ``/bridge/modes``)."""
        count = min(self.scenario.solver.n_modes, int(self.model.n_dof))
        # The modal basis already holds this solution; the full basis solves it here.
        result = self.bridge.modes if self.bridge.modes is not None else self.model.modes(count)
        freqs = np.asarray(result.frequencies_hz, dtype=np.float64)
        damping = np.asarray(
            getattr(result, "damping_ratios", np.zeros_like(freqs)), dtype=np.float64
        )
        return freqs, tuple(result.kinds), damping


def run_crossing(
    scenario: Any,
    *,
    model: DeckModel | None = None,
    duration_s: float | None = None,
    progress: ProgressCallback | None = None,
) -> CrossingResult:
    """Simulate one crossing of the scenario's test car (see :class:`CrossingSimulation`).

    Args:
        scenario: a :class:`sim_core.scenario.Scenario` (or any object with its fields).
        model: the bridge model; default ``sim_core.bridges.build_bridge(scenario.bridge)``.
        duration_s: overrides ``scenario.solver.duration_s``; 0 or None with a zero config
            value means "until the test car has left the deck".
        progress: called as ``progress(done_s, total_s, "simulated s")`` now and then.
    """
    start_wall = time.perf_counter()
    check_crossing_memory(scenario, duration_s=duration_s, model=model)
    sim = CrossingSimulation(scenario, model=model, duration_s=duration_s)
    samples = [sim.initialise()]
    contacts = [sim.contact_displacement_m()]
    deck = [sim.deck_motion_m()]
    iterations = np.zeros(sim.n_steps, dtype=np.int64)
    for n in range(sim.n_steps):
        sample = sim.step()
        iterations[n] = sim.last_iterations
        if sample is not None:
            samples.append(sample)
            contacts.append(sim.contact_displacement_m())
            deck.append(sim.deck_motion_m())
        if progress is not None and (n % 200 == 0 or n == sim.n_steps - 1):
            progress((n + 1) * sim.dt_s, sim.n_steps * sim.dt_s, "simulated s")
    modes, kinds, _ = sim.modal_truth()
    t = np.array([s.t_s for s in samples])
    x = np.array([s.x_m for s in samples])
    acc = np.array([s.acceleration_mps2 for s in samples])
    contact = np.array(contacts)
    truth = np.array(deck)
    windy = [s for s in samples if s.anemometer_mps is not None]
    return CrossingResult(
        t_s=t,
        x_m=x,
        on_bridge=np.array([s.on_bridge for s in samples]),
        acc_lateral_mps2=acc[:, 1],
        acc_vertical_mps2=acc[:, 2],
        imu_specific_force_mps2=np.array([s.specific_force_mps2 for s in samples]),
        imu_angular_velocity_rps=np.array([s.angular_velocity_rps for s in samples]),
        u_vehicle_m=np.array([s.position_m[2] for s in samples]),
        u_contact_m=contact[:, 0],
        u_contact_lateral_m=contact[:, 1],
        deck_lateral_m=truth[:, 0],
        deck_vertical_m=truth[:, 1],
        anemometer_t_s=np.array([s.t_s for s in windy], dtype=np.float64),
        anemometer_mps=np.array([s.anemometer_mps for s in windy], dtype=np.float64).reshape(
            -1, 3
        ),
        iterations=iterations,
        pass_index=np.array([s.pass_index for s in samples], dtype=np.int64),
        car_speed_mps=np.array([s.speed_mps for s in samples], dtype=np.float64),
        modal_frequencies_hz=modes,
        modal_kinds=kinds,
        deck_length_m=sim.deck_length_m,
        speed_mps=sim.speed_mps,
        wall_s=time.perf_counter() - start_wall,
        info={
            "n_traffic_vehicles": sim.n_traffic_vehicles,
            "n_steps": sim.n_steps,
            "basis": scenario.solver.basis,
            "n_unknowns": sim.bridge.n,
        },
    )


def _road_for(
    scenario: Any, stream: str, groups: list[VehicleGroup], duration_s: float
) -> RoadProfile:
    """One lane's road profile, long enough for every wheel of ``groups`` over the run."""
    ranges = [g.station_range_m(duration_s) for g in groups]
    return RoadProfile.generate(
        scenario.road,
        x_min_m=min(low for low, _ in ranges) - _ROAD_MARGIN_M,
        x_max_m=max(high for _, high in ranges) + _ROAD_MARGIN_M,
        track_width_m=groups[0].model.track_width_m,
        rng=scenario.rng(stream),
    )


def spectral_summary(
    result: CrossingResult,
    *,
    lateral_band_hz: tuple[float, float] = (0.3, 2.0),
    vertical_band_hz: tuple[float, float] = (0.1, 5.0),
    count: int = 2,
    match_fraction: float = 0.05,
) -> dict[str, Any]:
    """Identified peaks of the on-bridge acceleration spectra against the model's modes.

    For each channel, the ``count`` largest peaks in the band (Hann window, 4x padding,
    log-parabolic refinement) of the test car's acceleration while its mass centre is on
    the deck on its first pass (one crossing, as in the paper; several passes are
    combined by ``sim_core.identify.averaging``); a peak is paired with the nearest model
    frequency of the matching kind ("lateral" for the lateral channel, "vertical" for the
    vertical one, any kind when the model has no kinds), with the relative error, only when
    that mode lies within ``match_fraction`` of it (the 5 % of the estimator's benchmark);
    otherwise ``model_hz`` and ``relative_error`` are None: a raw spectrum's peak far from
    every mode is the car's or the wind's, not a badly identified mode.
    """
    mask = result.on_bridge & (result.pass_index == 0)
    if mask.sum() < 16:
        raise VbiError("the test car spent fewer than 16 samples on the deck")
    t = result.t_s[mask]
    rate = 1.0 / float(np.median(np.diff(t)))
    out: dict[str, Any] = {
        "on_bridge_s": float(t[-1] - t[0]),
        "resolution_hz": rate / t.size,
        "crossing_blur_hz": result.speed_mps / (2.0 * result.deck_length_m),
    }
    channels = {
        "lateral": (result.acc_lateral_mps2[mask], lateral_band_hz, "lateral"),
        "vertical": (result.acc_vertical_mps2[mask], vertical_band_hz, "vertical"),
    }
    for name, (signal, band, kind) in channels.items():
        if not np.any(signal):
            out[name] = {"band_hz": list(band), "peaks": []}
            continue
        spectrum = amplitude_spectrum(signal, rate)
        peaks = find_peaks_in_band(spectrum, band, count=count)
        kinds = np.array(result.modal_kinds) if result.modal_kinds else None
        if kinds is not None and np.any(kinds == kind):
            candidates = result.modal_frequencies_hz[kinds == kind]
        else:
            candidates = result.modal_frequencies_hz
        rows = []
        for peak in peaks:
            nearest = float(candidates[np.argmin(np.abs(candidates - peak.frequency_hz))])
            error = (peak.frequency_hz - nearest) / nearest
            matched = abs(error) <= match_fraction
            rows.append(
                {
                    "frequency_hz": peak.frequency_hz,
                    "amplitude": peak.amplitude,
                    "model_hz": nearest if matched else None,
                    "relative_error": error if matched else None,
                }
            )
        out[name] = {
            "band_hz": list(band),
            "peaks": rows,
            "model_hz": [float(f) for f in candidates if band[0] <= f <= band[1]],
        }
    return out


def default_estimator_config(result: CrossingResult, scenario: Any) -> Any:
    """The estimator node's defaults for this record: the deck's extent, and the car
    removed when its model has a sway DOF (the sprung mass of eq. 1 has none)."""
    from sim_core.identify.tracker import EstimatorConfig

    sway = "y" in VehicleModel.from_config(scenario.test_car).dof_names
    return EstimatorConfig(bridge_end_m=result.deck_length_m, remove_vehicle=sway)


def estimate_crossing(
    result: CrossingResult,
    scenario: Any,
    config: Any | None = None,
    *,
    odometry_every: int = 4,
) -> list[Any]:
    """The online estimator over a simulated record, fed as the ROS graph feeds the node.

    IMU samples (specific force and gyro) go in at every sample and the station at every
    ``odometry_every``-th (the simulator node's default, 50 Hz); returns every
    :class:`~sim_core.identify.tracker.Estimate` (the finals have ``final`` set, one per
    pass). ``config`` defaults to :func:`default_estimator_config`; the car's model comes
    from ``scenario`` (``OnlineEstimator.for_scenario``).
    """
    from sim_core.identify.tracker import OnlineEstimator

    cfg = default_estimator_config(result, scenario) if config is None else config
    estimator = OnlineEstimator.for_scenario(cfg, scenario)
    return feed_crossing(estimator, result, odometry_every=odometry_every)


def feed_crossing(estimator: Any, result: CrossingResult, *, odometry_every: int = 4) -> list[Any]:
    """Feed a simulated record to an :class:`~sim_core.identify.tracker.OnlineEstimator` as
    the ROS graph feeds the node (see :func:`estimate_crossing`); returns its estimates and
    leaves the estimator with what it kept (e.g. ``pass_spectra``). The anemometer's
    readings go in at their own instants, each before the IMU sample of the same stamp (as
    the simulator node publishes them)."""
    t_ns = np.round(result.t_s * 1e9).astype(np.int64)
    wind_ns = np.round(result.anemometer_t_s * 1e9).astype(np.int64)
    wind = result.anemometer_mps
    out: list[Any] = []
    j = 0
    for i in range(t_ns.size):
        while j < wind_ns.size and wind_ns[j] <= t_ns[i]:
            out += estimator.add_anemometer(int(wind_ns[j]), wind[j])
            j += 1
        out += estimator.add_imu(
            int(t_ns[i]), result.imu_specific_force_mps2[i], result.imu_angular_velocity_rps[i]
        )
        if i % odometry_every == 0:
            out += estimator.add_odometry(int(t_ns[i]), float(result.x_m[i]))
    return out
