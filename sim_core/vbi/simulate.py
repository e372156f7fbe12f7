"""One offline crossing of the test car over the bridge (``vbi simulate``).

Builds, from a scenario: the bridge model (``sim_core.bridges``), the wind field and its
loads (``sim_core.wind``), the road profiles of the test car's and the traffic's lanes
(``sim_core.road``), the test car and the traffic stream (``sim_core.vehicle``) and the
car's sensors (``sim_core.sensors``), then runs :class:`~sim_core.vbi.coupling.CoupledSolver`
until the test car has left the deck (or for ``solver.duration_s``) and records the test car
at the IMU rate.
:class:`CrossingSimulation` is the stepping form that the ROS simulator node drives;
:func:`run_crossing` runs it to the end.

With ``test_car.passes`` > 1 the car crosses several times (:mod:`sim_core.vehicle.passes`),
one vehicle group per pass, all stepped together.

Random streams (``Scenario.rng(name)``): ``"wind"``, ``"road.test_car"``,
``"road.test_car.return"`` (the mirrored lane of return passes), ``"road.traffic"``, and the
sensors' (:mod:`sim_core.sensors.streams`); the same seed gives the same output bit for bit.
The sensors draw sample by sample, so a live run that stops early holds exactly the first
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
from sim_core.sensors.streams import CarSensors, MountKinematics
from sim_core.vbi.bridge import BridgeSubsystem, ContactProbe, DeckModel
from sim_core.vbi.budget import check_crossing_memory
from sim_core.vbi.coupling import CoupledSolver, StepRecord, VehicleLane
from sim_core.vbi.errors import VbiError
from sim_core.vbi.loads import NoVehicleLoad, VehicleLoad
from sim_core.vehicle.config import TestCarConfig, TrafficConfig
from sim_core.vehicle.driver import SteeringRemnant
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
        imu_stamp_ns: the stamps the IMU driver gives the samples (K,) int64, ns
            (:mod:`sim_core.sensors.clock`; ``t_s`` is the true sample time).
        imu_received: (K,) False for a sample lost in a gap (never published).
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
            (:mod:`sim_core.sensors.anemometer`); empty when it is disabled.
        iterations: vehicle solves per time step (n_steps,).
        pass_index: the pass each sample was recorded from (K,) (see
            ``sim_core.vehicle.passes``; all 0 for one pass).
        car_speed_mps: the test car's speed at each sample (K,) m/s (``speed_mps`` at
            all of them without a driver, ``sim_core.vehicle.driver``).
        modal_frequencies_hz, modal_kinds: the bridge model's modes (for comparison).
        yaw_rad, steer_rad: the body's yaw from its driving direction and the front
            road-wheel angle (K,) rad, +left (zero on the rail); yaw_rate_rps its rate.
        lateral_offset_m: the mass centre's offset from the lane centre along map y (K,) m.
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
    imu_stamp_ns: NDArray[np.int64]
    imu_received: NDArray[np.bool_]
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
    yaw_rate_rps: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    yaw_rad: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    steer_rad: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    lateral_offset_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    @property
    def sdlp_m(self) -> float:
        """Standard deviation of the lateral position (SDLP) over the run, m: of
        :attr:`lateral_offset_m` (on the rail, the body's sway on its lateral springs)."""
        return float(np.std(self.lateral_offset_m)) if self.lateral_offset_m.size else 0.0

    @property
    def yaw_rate_rms_rps(self) -> float:
        """RMS of the true yaw rate over the run, rad/s (the gyro's z without its errors)."""
        rate = self.yaw_rate_rps
        return float(np.sqrt(np.mean(rate**2))) if rate.size else 0.0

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
            "imu_stamp_ns": self.imu_stamp_ns,
            "imu_received": self.imu_received,
            "pass_index": self.pass_index,
            "car_speed_mps": self.car_speed_mps,
            "deck_lateral_m": self.deck_lateral_m,
            "deck_vertical_m": self.deck_vertical_m,
            "anemometer_t_s": self.anemometer_t_s,
            "anemometer_mps": self.anemometer_mps,
            "yaw_rad": self.yaw_rad,
            "steer_rad": self.steer_rad,
            "lateral_offset_m": self.lateral_offset_m,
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
        roll_rad, pitch_rad: body attitude (yaw: :attr:`yaw_rad`), rad.
        roll_rate_rps, pitch_rate_rps: their rates (noise-free), rad/s.
        body_yaw_rad, yaw_rate_rps: the body's yaw from its driving direction (+left) and
            its rate, rad and rad/s (0 on the rail).
        steer_rad: the front road-wheel angle (+left), rad (0 on the rail).
        acceleration_mps2: kinematic acceleration of the IMU mount (3,) FLU, no gravity.
        specific_force_mps2, angular_velocity_rps: IMU outputs (3,) FLU, with the part's
            errors and gravity (REP 145).
        stamp_ns: the IMU driver's stamp of the sample, ns (:mod:`sim_core.sensors.clock`).
        received: False for a sample lost in a gap (the node does not publish it).
        iterations: vehicle solves of the last step (0 at t = 0).
        heading: +1 driving toward map +x, -1 toward -x (a return pass).
        pass_index: the pass recorded (``sim_core.vehicle.passes``).
        anemometer_mps: the roof anemometer's reading (3,) m/s, body FLU
            (:mod:`sim_core.sensors.anemometer`), at its instants; None at the others.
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
    stamp_ns: int = 0
    received: bool = True
    heading: int = 1
    pass_index: int = 0
    anemometer_mps: NDArray[np.float64] | None = None
    body_yaw_rad: float = 0.0
    yaw_rate_rps: float = 0.0
    steer_rad: float = 0.0

    @property
    def yaw_rad(self) -> float:
        """Heading of the body x axis in ``map`` (0 toward +x, pi toward -x, plus the
        body's yaw), rad."""
        return (0.0 if self.heading > 0 else math.pi) + self.body_yaw_rad

    @property
    def velocity_body_mps(self) -> NDArray[np.float64]:
        """:attr:`velocity_mps` in FLU ``base_link`` axes (small angles: the lateral one is
        the side slip ``y' - v psi``), m/s."""
        forward = self.heading * self.velocity_mps[0]
        return np.array(
            [
                forward,
                self.heading * self.velocity_mps[1] - forward * self.body_yaw_rad,
                self.velocity_mps[2],
            ]
        )


@dataclass(frozen=True)
class SampleBlock:
    """The test car's samples at the IMU instants of one :meth:`CrossingSimulation.advance`
    call (K samples): :class:`VehicleSample`'s fields as arrays (K,) or (K, 3), with the
    deck under the car.

    Attributes:
        steps: solver steps the call took; iterations: their vehicle solves (steps,).
        sample_iterations: the vehicle solves of each sample's step (0 at t = 0).
        anemometer_mps: the anemometer's readings (K, 3), NaN between its instants.
        contact_m: the deck's displacement under the first wheel (K, 2): vertical, and
            lateral in body y (0 without a lateral contact), m.
        deck_m: the deck's ground truth at the front axle (K, 2): lateral along map y and
            vertical, m (:meth:`CrossingSimulation.deck_motion_m`).
        The rest: as :class:`VehicleSample`.
    """

    steps: int
    iterations: NDArray[np.int64]
    t_s: NDArray[np.float64]
    x_m: NDArray[np.float64]
    on_bridge: NDArray[np.bool_]
    speed_mps: NDArray[np.float64]
    position_m: NDArray[np.float64]
    velocity_mps: NDArray[np.float64]
    roll_rad: NDArray[np.float64]
    pitch_rad: NDArray[np.float64]
    roll_rate_rps: NDArray[np.float64]
    pitch_rate_rps: NDArray[np.float64]
    acceleration_mps2: NDArray[np.float64]
    specific_force_mps2: NDArray[np.float64]
    angular_velocity_rps: NDArray[np.float64]
    stamp_ns: NDArray[np.int64]
    received: NDArray[np.bool_]
    sample_iterations: NDArray[np.int64]
    heading: NDArray[np.int64]
    pass_index: NDArray[np.int64]
    anemometer_mps: NDArray[np.float64]
    contact_m: NDArray[np.float64]
    deck_m: NDArray[np.float64]
    yaw_rad: NDArray[np.float64]
    yaw_rate_rps: NDArray[np.float64]
    steer_rad: NDArray[np.float64]

    def sample(self, i: int) -> VehicleSample:
        """Sample i as a :class:`VehicleSample`."""
        wind = self.anemometer_mps[i]
        return VehicleSample(
            t_s=float(self.t_s[i]),
            x_m=float(self.x_m[i]),
            on_bridge=bool(self.on_bridge[i]),
            speed_mps=float(self.speed_mps[i]),
            position_m=self.position_m[i].copy(),
            velocity_mps=self.velocity_mps[i].copy(),
            roll_rad=float(self.roll_rad[i]),
            pitch_rad=float(self.pitch_rad[i]),
            roll_rate_rps=float(self.roll_rate_rps[i]),
            pitch_rate_rps=float(self.pitch_rate_rps[i]),
            acceleration_mps2=self.acceleration_mps2[i].copy(),
            specific_force_mps2=self.specific_force_mps2[i].copy(),
            angular_velocity_rps=self.angular_velocity_rps[i].copy(),
            iterations=int(self.sample_iterations[i]),
            stamp_ns=int(self.stamp_ns[i]),
            received=bool(self.received[i]),
            heading=int(self.heading[i]),
            pass_index=int(self.pass_index[i]),
            anemometer_mps=None if np.isnan(wind[0]) else wind.copy(),
            body_yaw_rad=float(self.yaw_rad[i]),
            yaw_rate_rps=float(self.yaw_rate_rps[i]),
            steer_rad=float(self.steer_rad[i]),
        )

    @staticmethod
    def join(blocks: list[SampleBlock]) -> SampleBlock:
        """The blocks one after the other."""
        fields = {
            name: np.concatenate([getattr(b, name) for b in blocks])
            for name in SampleBlock.__dataclass_fields__
            if name != "steps"
        }
        return SampleBlock(steps=sum(b.steps for b in blocks), **fields)


class CrossingSimulation:
    """One crossing of the scenario's test car, advanced a block of steps at a time
    (:meth:`advance`; :meth:`step` is a block of one).

    Used by :func:`run_crossing` (offline) and by the ROS simulator node, so that both
    produce the same samples bit for bit: the same solver steps in any blocks, and the
    sensors' draws sample by sample in the same order.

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
        SensorError: if the IMU rate does not divide the solver rate, or the anemometer's
            does not divide the IMU's.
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
        CarSensors.check_rates(scenario, self.dt_s)
        deck_load, car_wind, traffic_wind = _wind_loads(
            scenario, model, self.duration_s, wind_field
        )
        #: The test car's IMU, anemometer and sample clock (the anemometer reads the wind
        #: at the car, None in calm air).
        self.sensors = CarSensors(scenario, self.dt_s, getattr(car_wind, "field", None))
        self.imu_every = self.sensors.imu_every
        self.bridge = BridgeSubsystem(model, solver_cfg)
        self.car_model = VehicleModel.from_config(car_cfg, scenario.driver)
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
                remnant=_remnant(
                    self.car_model, scenario, f"driver.steering.{heading:+d}", len(mine)
                ),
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
                truck = VehicleModel.from_config(traffic_cfg, scenario.driver)
                group = VehicleGroup(
                    truck,
                    remnant=_remnant(
                        truck, scenario, "driver.steering.traffic", ring.starts_m.size
                    ),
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
        # point_motion is linear in q: its (n_dof, 3) map of the IMU mount, built once.
        self._mount_map = self.car_model.point_motion(
            np.eye(self.car_model.n_dof), self.sensors.imu.mount_m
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
        # car group -> its first entry in the solver's flat vehicle state
        self._car_dof0: dict[int, int] = {}
        at = 0
        for lane in self.solver.lanes:
            for g, car in enumerate(self.car_groups):
                if lane.group is car:
                    self._car_dof0[g] = at
            at += lane.group.n_vehicles * lane.group.model.n_dof
        # The contacts recorded at every step: each pass's first vertical and first lateral
        # (its vertical again without one), columns 2 p and 2 p + 1 for pass p.
        lateral_at = self._first_lateral if self._first_lateral >= 0 else self._first_vertical
        which = np.array(
            [
                [
                    self._slot[p.index][2] + self._first_vertical,
                    self._slot[p.index][2] + lateral_at,
                ]
                for p in self.passes
            ],
            dtype=np.intp,
        ).ravel()
        self._pass_column = {p.index: i for i, p in enumerate(self.passes)}
        rows = max(1, solver_cfg.input_block_steps)
        self._record = StepRecord(
            np.empty((rows, self.bridge.n)),
            np.empty((rows, 3, at)),
            which,
            np.empty((rows, which.size)),
        )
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
        return self.initialise_samples().sample(0)

    def initialise_samples(self) -> SampleBlock:
        """:meth:`initialise`, with the first sample as a block of one (with the deck's
        displacement under the wheel and its ground truth)."""
        self.solver.initialise()
        self.initialised = True
        contacts = self.solver.contact_displacement()[self._record.which]
        return self._samples(
            0,
            np.zeros(0, dtype=np.int64),
            np.array([0]),
            self.bridge.state.u[None, :],
            self.solver.vehicle_states()[None],
            contacts[None, :],
            np.zeros(1, dtype=np.int64),
        )

    def step(self) -> VehicleSample | None:
        """Advance one solver step; the IMU sample when the step ends on an IMU instant.

        Raises:
            CouplingError: if the bridge-vehicle iteration does not converge.
            VbiError: if called after the last step.
        """
        block = self.advance(1)
        return block.sample(0) if block.t_s.size else None

    def advance(self, max_steps: int | None = None) -> SampleBlock:
        """Advance up to ``max_steps`` solver steps (default: as many as one call of
        :meth:`CoupledSolver.advance` takes, at most ``solver.input_block_steps``); the IMU
        samples of the instants passed, the same numbers as :meth:`step` would give.

        Raises:
            CouplingError: if the bridge-vehicle iteration does not converge.
            VbiError: before :meth:`initialise` or after the last step.
        """
        if not self.initialised:
            raise VbiError("CrossingSimulation.step() before initialise()")
        if self.done:
            raise VbiError(f"the crossing has ended at t = {self.duration_s:g} s")
        record = self._record
        limit = record.u.shape[0] if max_steps is None else min(max_steps, record.u.shape[0])
        first = self.step_index
        report = self.solver.advance(min(limit, self.n_steps - first), record)
        self.step_index = first + report.steps
        self.last_iterations = int(report.iterations[-1])
        steps = np.arange(first + 1, self.step_index + 1)
        rows = np.flatnonzero(steps % self.imu_every == 0)
        return self._samples(
            report.steps,
            report.iterations,
            steps[rows],
            record.u[rows],
            record.vehicles[rows],
            record.contacts[rows],
            report.iterations[rows],
        )

    @property
    def current_pass(self) -> Pass:
        """The pass recorded at the current time (``sim_core.vehicle.passes``)."""
        return pass_at(self.passes, self.t_s)

    def contact_displacement_m(self) -> tuple[float, float]:
        """Deck displacement under the current pass's first wheel, vertical and lateral
        (body y; 0 if none), m."""
        contact = self.solver.contact_displacement()[self._record.which]
        column = 2 * self._pass_column[self.current_pass.index]
        lateral = contact[column + 1] if self._first_lateral >= 0 else 0.0
        return float(contact[column]), float(lateral)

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
        step = np.array([self.step_index])
        stations = self._stations(group, step, np.array([vehicle]))
        truth = self._deck_truth(group, stations, self.bridge.state.u[None, :])
        return float(truth[0, 0]), float(truth[0, 1])

    def _stations(
        self, group: int, steps: NDArray[np.int64], vehicles: NDArray[np.intp]
    ) -> NDArray[np.float64]:
        """Mass-centre stations (K,) of a car group's vehicles at the steps (K,), m."""
        car = self.car_groups[group]
        if car.drives is None:
            return car.start_x_m[vehicles] + car.velocity_mps * (steps * self.dt_s)
        stations = self._driven(group, steps)[0]
        return stations[np.arange(steps.size), vehicles]

    def _deck_truth(
        self, group: int, stations_m: NDArray[np.float64], u: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The deck's ground truth (K, 2), lateral and vertical, m, at the front axles of a
        car group's vehicles at mass-centre stations (K,) for the bridge states u (K, n)."""
        car = self.car_groups[group]
        probe = self._deck_probes.get(group)
        if probe is None:
            probe = self._deck_probes[group] = self.solver.table.probe(
                np.full(2, car.lane_offset_m), np.array([1, 2], dtype=np.intp)
            )
        x = np.asarray(stations_m, dtype=np.float64) + car.heading * self._front_m
        return probe.displacements_many(np.stack([x, x], axis=1), u)

    def _driven(
        self, group: int, steps: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Stations, speeds and forward accelerations (K, n_veh) of a driven car group at
        the steps (K,), increasing, from a table of ``_DRIVEN_STEPS`` steps (evaluating the
        drives step by step would cost more than the step)."""
        first, table = self._driven_table.get(group, (-1, None))
        if table is None or steps[0] < first or steps[-1] - first >= table[0].shape[0]:
            car = self.car_groups[group]
            span = max(_DRIVEN_STEPS, int(steps[-1] - steps[0]) + 1)
            times: NDArray[np.float64] = (
                int(steps[0]) + np.arange(span, dtype=np.float64)
            ) * self.dt_s
            table = (car.positions_m(times), car.speeds_mps(times), car.accelerations_mps2(times))
            first = int(steps[0])
            self._driven_table[group] = (first, table)
        rows = steps - first
        return table[0][rows], table[1][rows], table[2][rows]

    def _samples(
        self,
        steps_taken: int,
        iterations: NDArray[np.int64],
        steps: NDArray[np.int64],
        u: NDArray[np.float64],
        vehicles: NDArray[np.float64],
        contacts: NDArray[np.float64],
        sample_iterations: NDArray[np.int64],
    ) -> SampleBlock:
        """The test car's samples at the IMU instants ``steps`` (K,) from the states at
        them: the bridge's u (K, n), the solver's flat vehicle states (K, 3, total) and the
        recorded contacts (K, C): the car's true kinematics, then what its sensors report
        (:class:`~sim_core.sensors.streams.CarSensors`, drawing sample by sample)."""
        count = steps.size
        t = np.asarray(steps * self.dt_s, dtype=np.float64)
        current = [pass_at(self.passes, float(tk)) for tk in t]
        slots = [self._slot[p.index] for p in current]
        group = np.array([slot[0] for slot in slots], dtype=np.intp)
        vehicle = np.array([slot[1] for slot in slots], dtype=np.intp)
        n = self.car_model.n_dof
        base = np.array([self._car_dof0[g] for g in group], dtype=np.intp) + vehicle * n
        columns = base[:, None] + np.arange(n)
        rows = np.arange(count)[:, None]
        q = vehicles[:, 0][rows, columns]
        v = vehicles[:, 1][rows, columns]
        a = vehicles[:, 2][rows, columns]
        acc = np.ascontiguousarray((a[:, None, :] @ self._mount_map)[:, 0, :])
        roll, pitch = self.car_model.tilt(q)
        roll_rate, pitch_rate = self.car_model.tilt(v)
        x = np.empty(count)
        speed = np.full(count, self.speed_mps)
        heading = np.empty(count, dtype=np.int64)
        truth = np.zeros((count, 2))
        for g in np.unique(group):
            mine = np.flatnonzero(group == g)
            car = self.car_groups[int(g)]
            heading[mine] = car.heading
            x[mine] = self._stations(int(g), steps[mine], vehicle[mine])
            if car.drives is not None:  # a driver: its speed, and the forward acceleration
                _, speeds, accelerations = self._driven(int(g), steps[mine])
                speed[mine] = speeds[np.arange(mine.size), vehicle[mine]]
                acc[mine, 0] += accelerations[np.arange(mine.size), vehicle[mine]]
            truth[mine] = self._deck_truth(int(g), x[mine], u[mine])
        # The true kinematics of the mount: body rates (K, 3) FLU, the yaw rate in z.
        yaw = self.car_model.yaw(q)
        angular_velocity = np.stack([roll_rate, pitch_rate, self.car_model.yaw(v)], axis=1)
        steer = np.zeros(count)
        if self.car_model.on_tyres:
            steer = q[:, self.car_model.dof_names.index("delta")] + self._remnant_angle(
                group, vehicle, t
            )
        zeros = np.zeros(count)
        sway = q[:, self._sway] if self._sway >= 0 else zeros
        sway_rate = v[:, self._sway] if self._sway >= 0 else zeros
        bounce, bounce_rate = q[:, self._bounce], v[:, self._bounce]
        lane = np.array([p.lane_offset_m for p in current])
        readings = self.sensors.measure(
            steps,
            MountKinematics(
                acceleration_mps2=acc,
                roll_rad=roll,
                pitch_rad=pitch,
                angular_velocity_rps=angular_velocity,
                velocity_level_mps=np.stack([speed, sway_rate, bounce_rate], axis=1),
                heading=heading,
                x_m=x,
                yaw_rad=yaw if self.car_model.on_tyres else None,
            ),
        )
        column = 2 * np.array([self._pass_column[p.index] for p in current], dtype=np.intp)
        contact = np.zeros((count, 2))
        if count:
            contact[:, 0] = contacts[np.arange(count), column]
            if self._first_lateral >= 0:
                contact[:, 1] = contacts[np.arange(count), column + 1]
        return SampleBlock(
            steps=steps_taken,
            iterations=iterations,
            t_s=t,
            x_m=x,
            on_bridge=(x >= 0.0) & (x <= self.deck_length_m),
            speed_mps=speed,
            position_m=np.stack([x, lane + heading * sway, bounce], axis=1),
            velocity_mps=np.stack([heading * speed, heading * sway_rate, bounce_rate], axis=1),
            roll_rad=roll,
            pitch_rad=pitch,
            roll_rate_rps=roll_rate,
            pitch_rate_rps=pitch_rate,
            acceleration_mps2=acc,
            specific_force_mps2=readings.specific_force_mps2,
            angular_velocity_rps=readings.angular_velocity_rps,
            stamp_ns=readings.stamp_ns,
            received=readings.received,
            sample_iterations=sample_iterations,
            heading=heading,
            pass_index=np.array([p.index for p in current], dtype=np.int64),
            anemometer_mps=readings.anemometer_mps,
            contact_m=contact,
            deck_m=truth,
            yaw_rad=np.asarray(yaw, dtype=np.float64),
            yaw_rate_rps=np.ascontiguousarray(angular_velocity[:, 2]),
            steer_rad=steer,
        )

    def _remnant_angle(
        self, group: NDArray[np.intp], vehicle: NDArray[np.intp], t: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The remnant's share of the steering (K,) rad of each sample's car."""
        out = np.zeros(t.size)
        for g in np.unique(group):
            remnant = self.car_groups[int(g)].remnant
            if remnant is None:
                continue
            mine = np.flatnonzero(group == g)
            out[mine] = remnant.angle_of(t[mine], vehicle[mine])
        return out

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


def _remnant(
    model: VehicleModel, scenario: Any, stream: str, count: int
) -> SteeringRemnant | None:
    """The drivers' remnant steering for ``count`` vehicles on tyres, each its own draw
    from the scenario's random stream ``stream`` (None on the rail)."""
    if not model.on_tyres or model.driver is None:
        return None
    gain = model.driver.preview_gain_radpm(model.speed_mps, float(np.ptp(model.x_offset_m)))
    return SteeringRemnant(model.driver, gain, count, scenario.rng(stream))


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
    blocks = [sim.initialise_samples()]
    while not sim.done:
        blocks.append(sim.advance())
        if progress is not None:
            progress(sim.t_s, sim.n_steps * sim.dt_s, "simulated s")
    record = SampleBlock.join(blocks)
    lanes = np.zeros(max(p.index for p in sim.passes) + 1)
    for p in sim.passes:
        lanes[p.index] = p.lane_offset_m
    lane_centre = lanes[record.pass_index]
    modes, kinds, _ = sim.modal_truth()
    windy = ~np.isnan(record.anemometer_mps[:, 0])
    return CrossingResult(
        t_s=record.t_s,
        x_m=record.x_m,
        on_bridge=record.on_bridge,
        acc_lateral_mps2=record.acceleration_mps2[:, 1].copy(),
        acc_vertical_mps2=record.acceleration_mps2[:, 2].copy(),
        imu_specific_force_mps2=record.specific_force_mps2,
        imu_angular_velocity_rps=record.angular_velocity_rps,
        imu_stamp_ns=record.stamp_ns,
        imu_received=record.received,
        u_vehicle_m=record.position_m[:, 2].copy(),
        u_contact_m=record.contact_m[:, 0].copy(),
        u_contact_lateral_m=record.contact_m[:, 1].copy(),
        deck_lateral_m=record.deck_m[:, 0].copy(),
        deck_vertical_m=record.deck_m[:, 1].copy(),
        anemometer_t_s=record.t_s[windy],
        anemometer_mps=record.anemometer_mps[windy].reshape(-1, 3),
        iterations=record.iterations,
        pass_index=record.pass_index,
        car_speed_mps=record.speed_mps,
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
        yaw_rate_rps=record.yaw_rate_rps,
        yaw_rad=record.yaw_rad,
        steer_rad=record.steer_rad,
        lateral_offset_m=record.position_m[:, 1] - lane_centre,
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
    removed when its model has a sway DOF (the sprung mass of eq. 1 has none:
    ``EstimatorConfig.for_map``)."""
    from sim_core.identify.tracker import EstimatorConfig

    return EstimatorConfig.for_map("lateral", scenario, bridge_end_m=result.deck_length_m)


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
    leaves the estimator with what it kept (e.g. ``pass_spectra``). The IMU samples go in
    with the driver's stamps (``imu_stamp_ns``), those lost in gaps not at all; odometry and
    the anemometer at the simulation's times, the anemometer's readings each before the IMU
    sample of the same time (as the simulator node publishes them)."""
    t_ns = np.round(result.t_s * 1e9).astype(np.int64)
    wind_ns = np.round(result.anemometer_t_s * 1e9).astype(np.int64)
    wind = result.anemometer_mps
    out: list[Any] = []
    j = 0
    for i in range(t_ns.size):
        while j < wind_ns.size and wind_ns[j] <= t_ns[i]:
            out += estimator.add_anemometer(int(wind_ns[j]), wind[j])
            j += 1
        if result.imu_received[i]:
            out += estimator.add_imu(
                int(result.imu_stamp_ns[i]),
                result.imu_specific_force_mps2[i],
                result.imu_angular_velocity_rps[i],
            )
        if i % odometry_every == 0:
            out += estimator.add_odometry(int(t_ns[i]), float(result.x_m[i]))
    return out
