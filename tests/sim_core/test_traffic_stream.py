"""The traffic stream a run steps (issue #21): a ring of slots for long runs, the same
vehicles on and near the deck at every instant as the whole stream."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.scenario import preset
from sim_core.vbi.simulate import (
    CrossingSimulation,
    TrafficStream,
    run_crossing,
    traffic_stream,
)
from sim_core.vehicle.config import TrafficConfig
from sim_core.vehicle.errors import VehicleError
from sim_core.vehicle.model import VehicleGroup, VehicleModel

KPH = preset("kph")
DECK_M = 510.0


def _stream_stations(traffic: TrafficConfig, t_s: float, low: float, high: float) -> np.ndarray:
    """Every mass centre of the infinite stream in [low, high) at t_s."""
    s = traffic.spacing_m
    x0 = traffic.phase_m + traffic.speed_mps * t_s
    j = np.arange(np.ceil((low - x0) / s), np.floor((high - x0) / s) + 1)
    x = x0 + s * j
    return np.sort(x[(x >= low) & (x < high)])


def test_a_single_kph_crossing_steps_every_vehicle_from_the_start() -> None:
    stream = traffic_stream(KPH.traffic, DECK_M, 30.565)
    assert stream.loop_m == 0.0
    assert stream.starts_m.size == 19
    # every vehicle whose wheels meet [0, L] during the run, no more
    reach = KPH.traffic.wheelbase_m
    ends = stream.starts_m + KPH.traffic.speed_mps * 30.565
    assert stream.starts_m.max() <= DECK_M + reach and ends.min() >= -reach
    assert stream.starts_m.max() + KPH.traffic.spacing_m > DECK_M + reach


def _ring(traffic: TrafficConfig, stream: TrafficStream) -> VehicleGroup:
    """The stream's vehicles as the simulation steps them, on 5 ms steps."""
    return VehicleGroup(
        VehicleModel.from_config(traffic),
        start_x_m=stream.starts_m,
        speed_mps=traffic.speed_mps,
        lane_offset_m=traffic.lane_offset_m,
        dt_s=0.005,
        loop_m=stream.loop_m,
        loop_start_m=stream.loop_start_m,
    )


@pytest.mark.parametrize("t_s", [0.0, 1.234, 47.0, 400.005])
def test_a_long_run_holds_the_stream_near_the_deck_in_a_ring(t_s: float) -> None:
    traffic = KPH.traffic
    stream = traffic_stream(traffic, DECK_M, 650.0)
    assert stream.loop_m > 0.0
    slots = stream.starts_m.size
    assert stream.loop_m == pytest.approx(slots * traffic.spacing_m)
    # the ring ends past the deck and begins at least approach_s of driving before it
    high = stream.loop_start_m + stream.loop_m
    assert high == pytest.approx(DECK_M + traffic.wheelbase_m)
    assert -stream.loop_start_m >= traffic.speed_mps * traffic.approach_s
    group = _ring(traffic, stream)
    x = np.sort(group.positions_m(t_s))
    expected = _stream_stations(traffic, t_s, stream.loop_start_m, high)
    np.testing.assert_allclose(x, expected, atol=1e-9)
    assert len(set(np.round(x, 6))) == slots


def test_a_slot_is_replaced_once_per_lap() -> None:
    traffic = KPH.traffic
    stream = traffic_stream(traffic, DECK_M, 650.0)
    group = _ring(traffic, stream)
    times = np.arange(0, 130001) * 0.005
    replaced = np.diff(group.laps(times), axis=0) != 0
    lap_s = stream.loop_m / traffic.speed_mps
    per_slot = replaced.sum(axis=0)
    assert set(per_slot) <= {int(650.0 // lap_s), int(650.0 // lap_s) + 1}
    # a replacement happens where the slot leaves the ring's far end, off the deck
    steps, slots = np.nonzero(replaced)
    before = group.positions_m(times[steps])[np.arange(steps.size), slots]
    assert np.all(before > DECK_M + traffic.wheelbase_m - traffic.speed_mps * 0.005 - 1e-9)
    low, high = group.station_range_m(650.0)
    assert low <= stream.loop_start_m - 2.9 and high >= DECK_M + traffic.wheelbase_m + 2.9


def test_a_ring_of_vehicles_gives_the_run_of_the_whole_stream() -> None:
    """Road off (its realisation depends on the lane's length) and the stream off the
    0.1 m grid of the steps (no wheel crosses a deck end exactly at a step, where a
    rounding of the station decides the step it leaves on): a run that recycles slots
    after 25 s of approach agrees with one that steps all 19 vehicles from t = 0, to
    rounding. The entering vehicles' transient from rest (slowest decay 1.05 1/s for the
    default truck) is e^-26 of its start when they reach the deck."""
    base = KPH.replace(
        road=KPH.road.replace(enabled=False),
        traffic=KPH.traffic.replace(phase_m=0.03),
    )
    runs = {}
    for approach_s in (25.0, 1000.0):
        scenario = base.replace(traffic=base.traffic.replace(approach_s=approach_s))
        runs[approach_s] = run_crossing(scenario).arrays(with_displacements=True)
    ring = CrossingSimulation(base.replace(traffic=base.traffic.replace(approach_s=25.0)))
    whole = CrossingSimulation(base.replace(traffic=base.traffic.replace(approach_s=1000.0)))
    assert ring.n_traffic_vehicles < whole.n_traffic_vehicles == 19
    assert ring.solver.lanes[-1].group.loop_m > 0.0
    for name, value in runs[1000.0].items():
        if value.dtype.kind != "f" or not value.size:
            continue
        peak = float(np.max(np.abs(value)))
        error = float(np.max(np.abs(runs[25.0][name] - value)))
        assert error <= 1e-9 * peak, (name, error / peak)


def test_a_negative_ring_is_refused() -> None:
    with pytest.raises(VehicleError, match="loop_m"):
        VehicleGroup(
            VehicleModel.from_config(KPH.traffic),
            start_x_m=np.zeros(2),
            speed_mps=20.0,
            lane_offset_m=0.0,
            dt_s=0.005,
            loop_m=-1.0,
        )


def test_a_replaced_vehicle_starts_at_rest_in_static_equilibrium() -> None:
    """Road off: a vehicle set at rest in static equilibrium under the wind of the step's
    end stays there exactly through that step (Newmark's average acceleration from
    (q_s, 0, 0) with K q_s = Q gives q_s, 0, 0), while the vehicle it replaces was
    swaying in the gusts."""
    scenario = KPH.replace(
        road=KPH.road.replace(enabled=False),
        traffic=KPH.traffic.replace(approach_s=25.0),
    )
    sim = CrossingSimulation(scenario)
    group = sim.solver.lanes[-1].group
    laps = group.laps(np.arange(sim.n_steps + 1) * sim.dt_s)
    step, slot = (int(i[0]) for i in np.nonzero(np.diff(laps, axis=0)))
    sim.initialise()
    while sim.step_index < step:
        sim.step()
    before = np.abs(group.state.v[slot]).max()
    assert before > 1e-4
    sim.step()  # the step at whose end the slot holds the stream's next vehicle
    assert float(group.positions_m(sim.t_s)[slot]) < group.loop_start_m + 1.0
    assert np.abs(group.state.v[slot]).max() < 1e-12 * 1e4 * before
    assert np.abs(group.state.a[slot]).max() < 1e-6
    assert np.abs(group.state.q[slot]).max() > 1e-4  # leaning in the wind, not zero
