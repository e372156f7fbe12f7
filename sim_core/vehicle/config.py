"""Vehicle and traffic configurations (Yau et al., section 5; Fig. 4).

The paper gives, for the traffic vehicles, mass 5 t, pitching inertia 15 t m^2, suspension
480 kN/m and 8.5 kN s/m, axle spacing 6 m, gap (v - 20) m with v in km/h, v = 72 km/h; for
the test car 1.5 t, 2 t m^2, 180 kN/m, 4.5 kN s/m. It gives no roll inertia, lateral
suspension, track width, wheelbase of the test car, heights or lanes. Assumed values and
their sources:

* Suspension values of the paper are read as per axle (split equally to the two wheels):
  the test car then bounces at 2.5 Hz, a traffic vehicle at 2.2 Hz, both plausible for
  stiff road vehicles; per wheel would give 3.5 and 3.1 Hz.
* Roll inertia: 0.5 t m^2 for the 1.5 t car (measured passenger cars 0.4-0.7 t m^2,
  Heydinger et al. 1999, SAE 1999-01-1336); 4 t m^2 for a 5 t vehicle (box estimate
  m (w^2 + h^2) / 12 with w = 2.3 m, h = 2.5 m).
* Track width 1.5 m (car) and 1.9 m (traffic); wheelbase 2.6 m (car), the paper's 6 m axle
  spacing (traffic); mass centre 0.55 m / 1.2 m above the road (Gillespie 1992,
  *Fundamentals of Vehicle Dynamics*, typical values).
* Lateral suspension: the lateral stiffness between the body and the wheels (suspension
  links, bushings and tyre sidewalls; the paper assumes no side slip at the contact)
  400 kN/m per axle for the car, 900 kN/m for the traffic vehicles, acting at a roll-centre
  height of 0.3 m / 0.6 m, with 3 kN s/m / 10 kN s/m damping. These put the cars' own
  sway-roll modes near 3 Hz and above, outside the 0.3-2 Hz band of the bridge's lateral
  modes, as for real cars (body roll modes of 1.5-3 Hz; Gillespie 1992).
* Tyres (``lateral = "tyre"``; the default is still the rail: on tyres the lateral
  estimator's recovery leaves the gyro's yaw-rate noise times the speed, and L1 is not
  confirmed, docs/estimator.md): a linear cornering
  stiffness per tyre, ``F_y = C alpha``. Gillespie (1992, pp. 347-355) gives radial tyres a
  cornering coefficient of about 0.15 (0.11-0.19) of the wheel load per degree, and
  0.25-0.30 for low-aspect-ratio tyres; at the car's 3.7 kN wheel load that is 32-63
  kN/rad, and Rajamani (2012, *Vehicle Dynamics and Control*, ch. 2 example) uses 80 kN/rad
  for a 1573 kg sedan: 60 kN/rad here. The truck's 12.3 kN wheel load at 0.14 per degree
  gives about 100 kN/rad. Yaw inertia: 2.5 t m^2 for the car (measured passenger cars 2-4 t
  m^2, Heydinger et al. 1999), 18 t m^2 for the 5 t truck (about its pitch plus roll
  inertia, the plate rule for a flat body). The tyre's relaxation length (0.3-0.6 m for car
  tyres, Pacejka 2012, *Tyre and Vehicle Dynamics*, ch. 7) lags the side force by sigma / v
  = 15-30 ms at 20 m/s, a first-order corner at 5-10 Hz, far above the 0.1-2 Hz of the
  driver's corrections and the bridge's lateral modes: it is neglected (the slip is
  quasi-steady). ``lateral = "rail"`` is the paper's no-side-slip car with the lateral
  suspension below, for the paper's comparison.
* Lanes on the 34.5 m KPH deck (two carriageways of three 3.5 m lanes, each with shoulders;
  y > 0 is left of +x, traffic keeps right): the test car drives in the outer lane at
  y = -9.75 m and the traffic stream in the middle lane at y = -6.25 m, both in +x.
* Test car speed 72 km/h = 20 m/s, the paper's traffic speed; it starts 100 m before the
  deck (x < 0 on the approach road).
"""

from __future__ import annotations

from dataclasses import dataclass

from sim_core.config import ConfigBase, param
from sim_core.errors import ConfigError

MODELS = ("two_axle", "sprung_mass")
LATERAL_MODELS = ("tyre", "rail")
G_MPS2 = 9.80665


@dataclass(frozen=True, kw_only=True)
class VehicleBodyConfig(ConfigBase):
    """Rigid body, suspension and geometry of one vehicle type (Fig. 4 or eq. 1).

    ``model = "sprung_mass"`` is the single vertical sprung mass of eq. 1 (mass, vertical
    stiffness and damping only, one contact point at the mass centre); ``"two_axle"`` is
    the 3D vehicle of Fig. 4 with bounce, pitch, roll and sway.
    """

    model: str = param("two_axle", doc="vehicle model", choices=MODELS)
    mass_kg: float = param(1500.0, unit="kg", doc="sprung (body) mass", gt=0.0)
    pitch_inertia_kgm2: float = param(
        2000.0, unit="kg m^2", doc="body pitching moment of inertia", gt=0.0
    )
    roll_inertia_kgm2: float = param(
        500.0, unit="kg m^2", doc="body rolling moment of inertia (assumed)", gt=0.0
    )
    vertical_stiffness_npm: float = param(
        180.0e3, unit="N/m", doc="vertical suspension stiffness per axle", gt=0.0
    )
    vertical_damping_nspm: float = param(
        4.5e3, unit="N s/m", doc="vertical suspension damping per axle", ge=0.0
    )
    lateral_stiffness_npm: float = param(
        400.0e3, unit="N/m", doc="lateral body-to-wheel stiffness per axle (assumed)", gt=0.0
    )
    lateral_damping_nspm: float = param(
        3.0e3, unit="N s/m", doc="lateral body-to-wheel damping per axle (assumed)", ge=0.0
    )
    wheelbase_m: float = param(2.6, unit="m", doc="distance between the axles", gt=0.0)
    front_axle_share: float = param(
        0.5, doc="fraction of the wheelbase from the mass centre to the rear axle", gt=0.0, lt=1.0
    )
    track_width_m: float = param(1.5, unit="m", doc="distance between wheel tracks", gt=0.0)
    cg_height_m: float = param(0.55, unit="m", doc="mass centre height above the road", gt=0.0)
    roll_centre_height_m: float = param(
        0.3, unit="m", doc="height above the road of the lateral suspension", ge=0.0
    )
    lateral: str = param(
        "rail",
        doc="lateral model: 'tyre' (slip, yaw, steered front wheels, a driver) or 'rail' "
        "(the paper's no side slip: a lateral spring at the roll centre ties it to the lane)",
        choices=LATERAL_MODELS,
    )
    cornering_stiffness_nprad: float = param(
        60.0e3, unit="N/rad", doc="linear cornering stiffness per tyre", gt=0.0, le=1.0e6
    )
    yaw_inertia_kgm2: float = param(
        2500.0, unit="kg m^2", doc="body yawing moment of inertia (assumed)", gt=0.0
    )

    def check(self) -> None:
        if self.roll_centre_height_m > self.cg_height_m:
            raise ConfigError(
                f"roll_centre_height_m = {self.roll_centre_height_m} m must not exceed "
                f"cg_height_m = {self.cg_height_m} m"
            )


@dataclass(frozen=True, kw_only=True)
class TestCarConfig(VehicleBodyConfig):
    """The instrumented test car: its body, lane, speed and start on the approach road."""

    __test__ = False  # not a pytest test class despite its name

    # Below walking pace a crossing lasts many minutes of 5 ms steps; above 100 m/s
    # (360 km/h) it is no road vehicle.
    speed_mps: float = param(20.0, unit="m/s", doc="constant driving speed", ge=0.5, le=100.0)
    lane_offset_m: float = param(
        -9.75, unit="m", doc="lateral offset of the lane centre from the deck axis (+ left)"
    )
    start_x_m: float = param(
        -100.0, unit="m", doc="mass centre station at t = 0 (negative: on the approach)", le=0.0
    )
    passes: int = param(
        1, doc="number of crossings of the deck (see sim_core.vehicle.passes)", ge=1, le=1000
    )
    pass_gap_s: float = param(
        20.0,
        unit="s",
        doc="time off the deck between one pass's exit and the next pass's entry",
        ge=0.0,
        le=3600.0,
    )
    return_passes: bool = param(
        False,
        doc="every second pass drives back (-x) in the mirrored lane (-lane_offset_m); "
        "otherwise all passes drive in +x in the same lane",
    )


@dataclass(frozen=True, kw_only=True)
class TrafficConfig(VehicleBodyConfig):
    """A stationary stream of identical vehicles in their own lane (section 5).

    Vehicles follow each other at a constant centre-to-centre spacing
    ``wheelbase_m + gap``, with the gap of the Taiwan MOTC rule ``(v_kmh - 20)`` m unless
    ``gap_m`` is given. The stream is infinite and periodic: a vehicle's mass centre is at
    ``phase_m + j * spacing + speed * t`` for every integer j. The simulation steps the
    vehicles between ``approach_s`` of driving before the deck and the deck's far end: each
    enters at rest in static equilibrium (the suspension's free transient decays in about
    1 / (zeta omega) = 0.6 s for the default truck's bounce, 2.2 Hz at zeta = 0.12, so
    ``approach_s`` leaves the response to the road and the wind stationary when it reaches
    the deck), and the slot of a vehicle that has left the deck takes the next one
    (``sim_core.vbi.simulate.traffic_stream``). The default 40 s exceeds a single crossing
    of the KPH deck (30.6 s at 72 km/h), so such a run keeps every vehicle from t = 0.
    """

    enabled: bool = param(True, doc="run the traffic stream")
    mass_kg: float = param(5000.0, unit="kg", doc="sprung (body) mass", gt=0.0)
    pitch_inertia_kgm2: float = param(
        15000.0, unit="kg m^2", doc="body pitching moment of inertia", gt=0.0
    )
    roll_inertia_kgm2: float = param(
        4000.0, unit="kg m^2", doc="body rolling moment of inertia (assumed)", gt=0.0
    )
    vertical_stiffness_npm: float = param(
        480.0e3, unit="N/m", doc="vertical suspension stiffness per axle", gt=0.0
    )
    vertical_damping_nspm: float = param(
        8.5e3, unit="N s/m", doc="vertical suspension damping per axle", ge=0.0
    )
    lateral_stiffness_npm: float = param(
        900.0e3, unit="N/m", doc="lateral body-to-wheel stiffness per axle (assumed)", gt=0.0
    )
    lateral_damping_nspm: float = param(
        10.0e3, unit="N s/m", doc="lateral body-to-wheel damping per axle (assumed)", ge=0.0
    )
    wheelbase_m: float = param(6.0, unit="m", doc="axle spacing", gt=0.0)
    track_width_m: float = param(1.9, unit="m", doc="distance between wheel tracks", gt=0.0)
    cg_height_m: float = param(1.2, unit="m", doc="mass centre height above the road", gt=0.0)
    roll_centre_height_m: float = param(
        0.6, unit="m", doc="height above the road of the lateral suspension", ge=0.0
    )
    cornering_stiffness_nprad: float = param(
        100.0e3, unit="N/rad", doc="linear cornering stiffness per tyre", gt=0.0, le=1.0e6
    )
    yaw_inertia_kgm2: float = param(
        18000.0, unit="kg m^2", doc="body yawing moment of inertia (assumed)", gt=0.0
    )
    speed_mps: float = param(20.0, unit="m/s", doc="constant speed of the stream", gt=0.0)
    gap_m: float | None = param(
        None, unit="m", doc="gap between vehicles; unset: (v_kmh - 20) m (Taiwan MOTC)", ge=0.0
    )
    lane_offset_m: float = param(
        -6.25, unit="m", doc="lateral offset of the lane centre from the deck axis (+ left)"
    )
    phase_m: float = param(
        0.0, unit="m", doc="station of one vehicle's mass centre at t = 0 (sets the stream)"
    )
    approach_s: float = param(
        40.0,
        unit="s",
        doc=(
            "time a vehicle drives on the approach road before it reaches the deck; it "
            "enters the simulation at rest that long before (in a longer run, it takes the "
            "slot of a vehicle that has left the deck)"
        ),
        gt=0.0,
    )

    @property
    def effective_gap_m(self) -> float:
        """The gap in m: ``gap_m`` if given, else ``3.6 v - 20`` (v in m/s, >= 0)."""
        if self.gap_m is not None:
            return self.gap_m
        return max(self.speed_mps * 3.6 - 20.0, 0.0)

    @property
    def spacing_m(self) -> float:
        """Centre-to-centre spacing of successive vehicles in m."""
        return self.wheelbase_m + self.effective_gap_m


def test_car_for_preset(name: str) -> TestCarConfig:
    """Test car of a preset.

    ``kph``: the paper's 1.5 t car (two-axle, Fig. 4). ``yang2004``: the sprung mass of
    Yang, Lin & Yau (2004), 1220 kg, 500 kN/m, undamped, entering the beam at t = 0 at
    10 m/s on the beam axis.
    """
    if name == "kph":
        return TestCarConfig()
    if name == "yang2004":
        return TestCarConfig(
            model="sprung_mass",
            mass_kg=1220.0,
            vertical_stiffness_npm=500.0e3,
            vertical_damping_nspm=0.0,
            speed_mps=10.0,
            lane_offset_m=0.0,
            start_x_m=0.0,
        )
    raise ConfigError(f"unknown preset {name!r} (known: kph, yang2004)")


test_car_for_preset.__test__ = False  # type: ignore[attr-defined]


def traffic_for_preset(name: str) -> TrafficConfig:
    """Traffic of a preset: the paper's stream for ``kph``, none for ``yang2004``."""
    if name == "kph":
        return TrafficConfig()
    if name == "yang2004":
        return TrafficConfig(enabled=False)
    raise ConfigError(f"unknown preset {name!r} (known: kph, yang2004)")
