"""The test car's passes (issue #8): schedule, mirrored driving and a two-pass run."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from sim_core.bridges import build_bridge
from sim_core.errors import ConfigError
from sim_core.road.config import RoadConfig
from sim_core.road.roughness import RoadProfile
from sim_core.scenario import preset
from sim_core.vbi.bridge import BridgeSubsystem
from sim_core.vbi.config import SolverConfig
from sim_core.vbi.coupling import CoupledSolver, VehicleLane
from sim_core.vbi.loads import NoVehicleLoad
from sim_core.vbi.simulate import run_crossing
from sim_core.vehicle.config import TestCarConfig
from sim_core.vehicle.errors import VehicleError
from sim_core.vehicle.model import DIRECTION_Y, VehicleGroup, VehicleModel
from sim_core.vehicle.passes import pass_at, pass_schedule, run_end_s

KPH = preset("kph")
YANG = preset("yang2004")


def test_schedule_alternates_heading_and_lane_and_joins_the_windows() -> None:
    car = TestCarConfig(
        speed_mps=20.0,
        start_x_m=-100.0,
        passes=4,
        pass_gap_s=10.0,
        return_passes=True,
        lane_offset_m=-9.75,
    )
    length = 500.0
    passes = pass_schedule(car, length)
    assert [p.heading for p in passes] == [1, -1, 1, -1]
    assert [p.lane_offset_m for p in passes] == [-9.75, 9.75, -9.75, 9.75]
    assert passes[0].enter_s == pytest.approx(5.0)
    for p in passes:
        near, far = (0.0, length) if p.heading > 0 else (length, 0.0)
        x_enter, x_exit = (
            p.start_x_m + p.heading * car.speed_mps * t for t in (p.enter_s, p.exit_s)
        )
        assert x_enter == pytest.approx(near) and x_exit == pytest.approx(far)
        assert p.window_start_s < p.enter_s < p.exit_s < p.window_end_s
    for before, after in pairwise(passes):
        assert after.enter_s - before.exit_s == pytest.approx(car.pass_gap_s)
        assert before.window_end_s == after.window_start_s
        # A U-turn off the deck: the station is continuous at the switch.
        t = before.window_end_s
        x_before = before.start_x_m + before.heading * car.speed_mps * t
        x_after = after.start_x_m + after.heading * car.speed_mps * t
        assert x_before == pytest.approx(x_after)
        assert pass_at(passes, t - 1e-6) is before and pass_at(passes, t) is after
    assert passes[0].window_start_s == 0.0 and passes[-1].window_end_s == float("inf")
    rear = car.front_axle_share * car.wheelbase_m
    assert run_end_s(car, length) == pytest.approx(passes[-1].exit_s + rear / car.speed_mps)


def test_one_direction_passes_share_the_lane_and_loop() -> None:
    car = TestCarConfig(passes=3, pass_gap_s=0.0)
    passes = pass_schedule(car, 300.0)
    assert {p.heading for p in passes} == {1} and {p.lane_offset_m for p in passes} == {
        car.lane_offset_m
    }
    assert passes[1].enter_s == pytest.approx(passes[0].exit_s)


def test_bad_pass_settings_are_refused() -> None:
    with pytest.raises(ConfigError, match="passes"):
        TestCarConfig(passes=0)
    with pytest.raises(ConfigError, match="pass_gap_s"):
        TestCarConfig(pass_gap_s=-1.0)
    model = VehicleModel.from_config(KPH.test_car)
    with pytest.raises(VehicleError, match="heading"):
        VehicleGroup(
            model, start_x_m=np.zeros(1), speed_mps=1.0, lane_offset_m=0.0, dt_s=0.01, heading=0
        )


def _yang_run(heading: int) -> np.ndarray:
    """A damped sprung mass over the yang2004 beam (smooth road, no wind), either way."""
    config = SolverConfig(dt_s=0.001, basis="full", contact_table_step_m=0.05)
    bridge = BridgeSubsystem(build_bridge(YANG.bridge), config)
    length = bridge.model.deck_length_m
    car = VehicleModel.sprung_mass(1220.0, 500.0e3, 5.0e3)
    group = VehicleGroup(
        car,
        start_x_m=np.array([0.0 if heading > 0 else length]),
        speed_mps=10.0,
        lane_offset_m=0.0,
        dt_s=config.dt_s,
        heading=heading,
    )
    road = RoadProfile.generate(
        RoadConfig(enabled=False),
        x_min_m=-1.0,
        x_max_m=length + 1.0,
        track_width_m=1.0,
        rng=np.random.default_rng(0),
    )
    solver = CoupledSolver(bridge, [VehicleLane(group, road, NoVehicleLoad())], config)
    solver.initialise()
    out = []
    for _ in range(round(length / 10.0 / config.dt_s)):
        solver.step()
        out.append(group.state.q[0, 0])
    return np.array(out)


def test_driving_back_over_a_symmetric_beam_mirrors_the_crossing() -> None:
    """The beam is symmetric, so the car's bounce is the same whichever end it starts from."""
    forward, back = _yang_run(1), _yang_run(-1)
    assert np.max(np.abs(back - forward)) < 1e-7 * np.max(np.abs(forward))


def test_a_return_pass_measures_lateral_contact_motion_in_body_axes() -> None:
    """For a car heading -x, its contact points mirror (front axle toward -x, left wheels
    toward -y) and the lateral rows change sign (body y = map -y)."""
    model = build_bridge(KPH.bridge)
    config = KPH.solver.replace(n_modes=12)
    bridge = BridgeSubsystem(model, config)
    car = VehicleModel.from_config(KPH.test_car)
    groups = [
        VehicleGroup(
            car,
            start_x_m=np.array([200.0]),
            speed_mps=20.0,
            lane_offset_m=sign * 9.75,
            dt_s=config.dt_s,
            heading=sign,
        )
        for sign in (1, -1)
    ]
    road = RoadProfile.smooth(-100.0, 900.0)
    solver = CoupledSolver(bridge, [VehicleLane(g, road, NoVehicleLoad()) for g in groups], config)
    rows = solver.rows_at(0)
    lateral = car.direction == DIRECTION_Y
    for k, g in enumerate(groups):
        x, y = g.contact_points(0.0)
        expected = solver.table.rows(x.ravel(), y.ravel(), car.direction).value
        expected[lateral] *= g.heading
        got = rows.value[k * car.n_elements : (k + 1) * car.n_elements]
        assert np.array_equal(got, expected)
    back_x, back_y = groups[1].contact_points(0.0)
    assert np.allclose(back_x[0], 200.0 - car.x_offset_m)
    assert np.allclose(back_y[0], -9.75 - car.y_offset_m)


@pytest.mark.slow
def test_two_passes_there_and_back_on_kph() -> None:
    """Two passes with a 6 s U-turn: both on the deck for L / v, the recorded car heading
    and lane follow the pass, the station is continuous, and the lateral response of the
    return pass is of the same size as the first's."""
    car = KPH.test_car.replace(passes=2, return_passes=True, pass_gap_s=6.0, start_x_m=-20.0)
    result = run_crossing(KPH.replace(test_car=car))
    length, speed = result.deck_length_m, result.speed_mps
    assert set(result.pass_index.tolist()) == {0, 1}
    dt = result.t_s[1] - result.t_s[0]
    for p in (0, 1):
        on = result.on_bridge & (result.pass_index == p)
        assert on.sum() * dt == pytest.approx(length / speed, abs=2 * dt)
    assert np.max(np.abs(np.diff(result.x_m))) <= speed * dt * (1 + 1e-9)
    back = result.pass_index == 1
    assert np.all(np.diff(result.x_m[back]) < 0) and np.all(np.diff(result.x_m[~back]) > 0)
    rms = [
        np.std(result.acc_lateral_mps2[result.on_bridge & (result.pass_index == p)])
        for p in (0, 1)
    ]
    assert 0.5 < rms[1] / rms[0] < 2.0
