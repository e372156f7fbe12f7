"""KPH crossings: reproducibility, cable moduli following the tension, and the acceptance
figures of the VBI issue (slow: one crossing takes about 10 s on these machines)."""

from __future__ import annotations

import subprocess
import sys
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sim_core.bridges import build_bridge
from sim_core.identify.spectrum import amplitude_spectrum, find_peaks_in_band
from sim_core.road.roughness import RoadProfile
from sim_core.scenario import Scenario, preset
from sim_core.vbi.bridge import BridgeSubsystem
from sim_core.vbi.config import SolverConfig
from sim_core.vbi.coupling import CoupledSolver, VehicleLane
from sim_core.vbi.loads import NoVehicleLoad
from sim_core.vbi.simulate import CrossingResult, run_crossing, spectral_summary
from sim_core.vehicle.model import VehicleGroup, VehicleModel

KPH = preset("kph")
VBI = str(Path(sys.executable).with_name("vbi"))


@cache
def _model() -> Any:
    return build_bridge(KPH.bridge)


@cache
def _crossing(scenario: Scenario) -> CrossingResult:
    return run_crossing(scenario, model=_model())


def _arrays(scenario: Scenario, model: Any) -> dict[str, np.ndarray]:
    return run_crossing(scenario, model=model).arrays(with_displacements=True)


def test_same_seed_same_output_bit_for_bit_across_processes(tmp_path: Path) -> None:
    """Two ``vbi simulate`` processes on KPH (1.5 s, the car entering the deck: wind, road,
    traffic and IMU noise active) write byte-identical files (the in-process test below
    checks that another seed changes the output).

    Within one process, KPH runs agree only to round-off: ARPACK (``eigsh`` in
    ``sim_core.fe.modal``) starts from a random vector of its own, whose state carries over
    between calls, so a second ``modes(60)`` mixes the close pylon pair (0.704, 0.712 Hz)
    differently."""
    scenario = tmp_path / "short.toml"
    scenario.write_text('preset = "kph"\n[test_car]\nstart_x_m = -10.0\n')
    files = []
    for name in ("a", "b"):
        done = subprocess.run(
            [
                VBI,
                "simulate",
                "--scenario",
                str(scenario),
                "--duration",
                "1.5",
                "--out",
                str(tmp_path / name),
                "--quiet",
            ],
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
        )
        assert done.returncode == 0, done.stderr
        files.append((tmp_path / name / "vehicle.npz").read_bytes())
    assert files[0] == files[1]
    with np.load(tmp_path / "a" / "vehicle.npz") as npz:
        assert npz["on_bridge"].any()


def test_same_seed_same_output_in_process_without_eigen() -> None:
    """yang2004 on one full FE beam with a class A road: bit for bit within a process. (One
    model for both runs: its Rayleigh coefficients come from an ARPACK solve, see above.)"""
    scenario = preset("yang2004")
    scenario = scenario.replace(road=scenario.road.replace(enabled=True))
    model = build_bridge(scenario.bridge)
    first, second = _arrays(scenario, model=model), _arrays(scenario, model=model)
    for key, value in first.items():
        assert np.array_equal(value, second[key]), key
    other = _arrays(scenario.replace(seed=5), model=model)
    assert not np.array_equal(first["acc_vertical_mps2"], other["acc_vertical_mps2"])


def test_cable_moduli_follow_the_current_tension() -> None:
    """Eq. 11 with T_f: at each update the bridge's stiffness is rebuilt at the tensions of
    the current displacement (here under a row of 5 t vehicles)."""
    model = _model()
    config = SolverConfig(cable_update_interval_s=0.1, n_modes=30)
    bridge = BridgeSubsystem(model, config)
    traffic = VehicleGroup(
        VehicleModel.from_config(KPH.traffic),
        start_x_m=np.arange(200.0, 400.0, 20.0),
        speed_mps=20.0,
        lane_offset_m=-6.25,
        dt_s=config.dt_s,
    )
    road = RoadProfile.smooth(150.0, 450.0)
    solver = CoupledSolver(bridge, [VehicleLane(traffic, road, NoVehicleLoad())], config)
    solver.initialise()
    for _ in range(20):
        solver.step()
    updated = solver.bridge.model
    assert updated is not model
    dead = model.cables.tension_dead_n
    current = updated.cable_tensions_current_n
    assert np.max(np.abs(current - dead) / dead) > 1e-3
    assert np.max(np.abs(updated.stiffness - model.stiffness)) > 0.0


@pytest.mark.slow
def test_kph_crossing_iterations_and_vertical_spectrum() -> None:
    """Default cross wind (20 m/s), traffic and class A road: 3-4 vehicle solves per step;
    the vertical acceleration is dominated by the roughness (three quarters of its variance
    on the deck) and its largest peaks sit at the car's own bounce and pitch (2.47, 2.70,
    2.78 Hz) and below, not at the bridge's vertical modes (0.28, 0.55 Hz)."""
    result = _crossing(KPH)
    assert result.iterations.max() <= 5 and result.iterations.min() >= 2
    smooth = _crossing(KPH.replace(road=KPH.road.replace(enabled=False)))
    on = result.on_bridge
    rough_var = np.var(result.acc_vertical_mps2[on])
    smooth_var = np.var(smooth.acc_vertical_mps2[on])
    assert smooth_var < 0.4 * rough_var  # measured 0.24
    spectrum = amplitude_spectrum(result.acc_vertical_mps2[on], 200.0)
    peak = max(find_peaks_in_band(spectrum, (0.1, 5.0), count=1), key=lambda p: p.amplitude)
    assert 1.5 < peak.frequency_hz < 3.0
    car = VehicleModel.from_config(KPH.test_car).natural_frequencies_hz()
    low = spectrum.frequency_hz < 0.6
    band = (spectrum.frequency_hz > 0.9 * car.min()) & (spectrum.frequency_hz < 1.1 * car[2])
    assert spectrum.amplitude[band].max() > 3.0 * spectrum.amplitude[low].max()


@pytest.mark.slow
def test_the_raw_spectrum_pairs_each_peak_with_its_nearest_mode() -> None:
    """The paper's raw single FFT of the car's lateral acceleration (``spectral_summary``):
    each peak of 0.3-1 Hz is paired with the nearest lateral mode of the model when that
    mode lies within 5 % of it, and with none otherwise (no error against a far mode). Whether the
    largest is L1 depends on the seed (on the realistic model: L1 within 5 % in 5 of 20
    seeds; most others peak at 0.9-1.0 Hz), which KPH_MODEL.md quotes; one seed proves
    nothing either way."""
    result = _crossing(KPH)
    summary = spectral_summary(result, lateral_band_hz=(0.3, 1.0), count=2)
    lateral = np.asarray(result.modal_frequencies_hz)[[k == "lateral" for k in result.modal_kinds]]
    assert summary["lateral"]["model_hz"][0] == pytest.approx(lateral[0])
    assert summary["lateral"]["peaks"]
    for peak in summary["lateral"]["peaks"]:
        assert 0.3 <= peak["frequency_hz"] <= 1.0
        nearest = lateral[np.argmin(np.abs(lateral - peak["frequency_hz"]))]
        error = (peak["frequency_hz"] - nearest) / nearest
        if abs(error) <= 0.05:
            assert peak["model_hz"] == pytest.approx(nearest)
            assert peak["relative_error"] == pytest.approx(error)
        else:
            assert peak["model_hz"] is None and peak["relative_error"] is None


@pytest.mark.slow
def test_the_deck_under_the_car_shows_both_lateral_modes_on_their_spans() -> None:
    """Ground truth (``deck_lateral_m``, no car, no noise): on the span each mode lives on,
    its deck acceleration stands above the 0.3-2 Hz median, in each of five seeds (the
    20-seed distribution is ``benchmarks/bench_deck_lateral.py``'s, quoted in
    KPH_MODEL.md). L2 is a side-span mode (92 % of its energy): over the whole crossing it
    is diluted by the main span's part of the record. Whether the *car* sees it is the
    estimator's problem, not the model's."""
    from sim_core.identify.deck_truth import deck_mode_visibility

    model = _model()
    modes = model.modes(30)
    lateral = modes.of_kind("lateral")[:2]
    l1, l2 = (float(modes.frequencies_hz[k]) for k in lateral)
    side_span_m = KPH.bridge.cable_stayed.side_span_m
    for seed in range(1, 6):
        result = _crossing(KPH.replace(seed=seed))
        on = result.on_bridge
        deck, x = result.deck_lateral_m[on], result.x_m[on]
        side = deck_mode_visibility(deck[x < side_span_m], 200.0, [l2])
        main = deck_mode_visibility(deck[x >= side_span_m], 200.0, [l1])
        assert side.above_median[0], (seed, side)
        assert main.above_median[0], (seed, main)
