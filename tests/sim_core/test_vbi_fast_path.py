"""The solver's fast path against its reference forms (issue #9: same physics, faster).

* Inputs tabulated in blocks of steps equal the step-by-step ones bit for bit.
* The vehicles' closed-form step response equals their Newmark trial step.
* The stacked deck point operators and the contact table's offset tables equal the
  point-by-point operators.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from sim_core.bridges import build_bridge
from sim_core.scenario import preset
from sim_core.vbi.bridge import ContactTable
from sim_core.vbi.simulate import run_crossing
from sim_core.vehicle.model import GroupState, VehicleGroup, VehicleModel

KPH = preset("kph")


@pytest.fixture(scope="module")
def kph_model():  # type: ignore[no-untyped-def]
    return build_bridge(KPH.bridge)


def test_block_size_does_not_change_a_bit(kph_model) -> None:  # type: ignore[no-untyped-def]
    """1.2 s with the test car driving onto the deck among the traffic, in wind: blocks of 1, 7 and
    200 steps (the last one clipped by the run's end) give identical records."""
    base = KPH.replace(test_car=KPH.test_car.replace(start_x_m=0.0))
    runs = [
        run_crossing(
            base.replace(solver=base.solver.replace(input_block_steps=block)),
            model=kph_model,
            duration_s=1.2,
        )
        for block in (1, 7, 200)
    ]
    reference = runs[0].arrays(with_displacements=True)
    assert np.all(runs[0].on_bridge) and runs[0].info["n_traffic_vehicles"] > 0
    for run in runs[1:]:
        for key, value in run.arrays(with_displacements=True).items():
            assert np.array_equal(value, reference[key]), key
        assert np.array_equal(run.iterations, runs[0].iterations)


def test_closed_form_vehicle_step_equals_the_newmark_trial() -> None:
    """response_terms + commit_response (f = z - z S + f0) against trial() for a random
    state, contact motion and wind load of the test car and of a traffic group."""
    rng = np.random.default_rng(7)
    for config, count in ((KPH.test_car, 1), (KPH.traffic, 5)):
        model = VehicleModel.from_config(config)
        group = VehicleGroup(
            model, start_x_m=np.zeros(count), speed_mps=20.0, lane_offset_m=1.0, dt_s=0.005
        )
        shape = (count, model.n_dof)
        group.state = GroupState(
            1e-3 * rng.standard_normal(shape),
            1e-2 * rng.standard_normal(shape),
            1e-1 * rng.standard_normal(shape),
        )
        contact = 1e-3 * rng.standard_normal((count, model.n_elements))
        rate = 1e-2 * rng.standard_normal((count, model.n_elements))
        load = 1e3 * rng.standard_normal((count, 6))
        state, element = group.trial(contact, rate, load)
        q0, f0, constant = group.response_terms(load)
        z = model.element_stiffness * contact + model.element_damping * rate
        forces = z - z @ group.force_feedback + f0
        scale = np.max(np.abs(element))
        assert np.max(np.abs(forces - element)) < 1e-10 * scale
        road = group.road_forces(element, load)
        assert np.max(np.abs((constant - forces) - road)) < 1e-10 * np.max(np.abs(road))
        fast = group.commit_response(q0, z)
        for name in ("q", "v", "a"):
            ref = getattr(state, name)
            assert np.max(np.abs(getattr(fast, name) - ref)) < 1e-10 * np.max(np.abs(ref)), name


def test_stacked_deck_operators_equal_the_pointwise_ones(kph_model) -> None:  # type: ignore[no-untyped-def]
    """Rows 3 s .. 3 s + 2 of the stacked operator are station s's, whatever the other
    stations (deck_point_operator, checked against the beam's closed forms in
    test_fe_beam.py, is the one-station case)."""
    rng = np.random.default_rng(3)
    length = kph_model.deck_length_m
    x = np.concatenate([[0.0, length], rng.uniform(0.0, length, 40)])
    for y, height in ((0.0, 0.0), (3.75, 0.0), (-5.0, 1.2)):
        stacked = kph_model.deck_point_operators(x, y, height_m=height)
        pointwise = sp.vstack(
            [kph_model.deck_point_operator(float(xi), y, height_m=height) for xi in x]
        )
        assert stacked.shape == pointwise.shape
        assert abs(stacked - pointwise).max() < 1e-14 * max(1.0, abs(y), abs(height))


def test_dense_contact_rows_equal_the_interpolated_operator(kph_model) -> None:  # type: ignore[no-untyped-def]
    """Rows of the offset tables against (1 - s) (H0 + y D)(x_j) + s (H0 + y D)(x_j+1),
    zero off the deck, for points on and off the deck in all three components."""
    modes = kph_model.modes(12)
    basis = np.asarray(modes.shapes)
    table = ContactTable(kph_model, basis, 0.5)
    rng = np.random.default_rng(5)
    x = np.concatenate(
        [[-3.0, 0.0, table.length_m, table.length_m + 2.0], rng.uniform(0, 500, 30)]
    )
    y = rng.choice([-1.8, 0.0, 3.2], x.size)
    comp = rng.integers(0, 3, x.size)
    rows = table.rows(x, y, comp)
    position = np.clip(x, 0.0, table.length_m) / table.step_m
    j = np.minimum(position.astype(int), table.stations_m.size - 2)
    s = position - j
    for p in range(x.size):
        left = table.h0[j[p], comp[p]] + y[p] * table.dh[j[p], comp[p]]
        right = table.h0[j[p] + 1, comp[p]] + y[p] * table.dh[j[p] + 1, comp[p]]
        expected = (1.0 - s[p]) * left + s[p] * right
        if not 0.0 <= x[p] <= table.length_m:
            expected = np.zeros(table.n)
        assert np.array_equal(rows.value[p], expected), p
        u = rng.standard_normal(table.n)
        assert rows.gather(u)[p] == pytest.approx(expected @ u, rel=1e-12, abs=1e-18)
    force = rng.standard_normal(x.size)
    assert np.allclose(rows.scatter(force), rows.value.T @ force, rtol=1e-12, atol=1e-15)
