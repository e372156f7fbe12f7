"""``vbi simulate``: one crossing of the test car over the bridge, offline (no ROS).

Runs :func:`sim_core.vbi.simulate.run_crossing` on the scenario (bridge, wind, road, traffic,
test car and IMU; the iteration-based wind/VBI solver) and writes ``DIR/vehicle.npz``
(default ``DIR`` = ``simulate_out``) with the test car's record at the IMU rate, SI units:

* ``t_s`` (K,) the true sample times; ``x_m`` (K,) mass-centre station along the deck
  (below 0 or beyond L off the deck); ``on_bridge`` (K,) bool, the mass centre is on the
  deck; ``pass_index`` (K,) the pass recorded (``test_car.passes``, see
  :mod:`sim_core.vehicle.passes`);
* ``acc_lateral_mps2``, ``acc_vertical_mps2`` (K,): body-y and body-z kinematic acceleration
  of the IMU mount, without gravity and noise;
* ``imu_specific_force_mps2`` (K, 3) FLU with gravity and the IMU's errors (REP 145);
  ``imu_angular_velocity_rps`` (K, 3) FLU with the IMU's errors (``sensors.realism``,
  docs/sensors.md); ``imu_stamp_ns`` (K,) int64, the stamps the IMU driver gives the
  samples (drift, latency, jitter; :mod:`sim_core.sensors.clock`) and ``imu_received``
  (K,) bool, False for a sample lost in a gap (the node never publishes it);
* ``deck_lateral_m``, ``deck_vertical_m`` (K,), every preset: ground truth, the deck's
  displacement in map axes (y left, z up) at the front axle's contact on the lane centre
  line, as the wheels ride on it (zero off the deck), without road profile or noise
  (:meth:`sim_core.vbi.simulate.CrossingSimulation.deck_motion_m`);
* ``anemometer_t_s`` (M,), ``anemometer_mps`` (M, 3): the roof anemometer's readings, the
  air velocity relative to its head in body FLU (:mod:`sim_core.sensors.anemometer`);
* ``yaw_rad``, ``steer_rad`` (K,): the body's yaw from its driving direction and the front
  road-wheel angle, rad, +left, and ``lateral_offset_m`` (K,): the mass centre's offset from
  the lane centre along map y, m (with ``test_car.lateral = "rail"`` the yaw and steering
  are zero and the offset is the body's sway on its lateral springs, millimetres);
* for ``yang2004`` also ``u_vehicle_m`` (body vertical displacement from its static state)
  and ``u_contact_m`` (deck deflection under the wheel), to compare with eq. 3.

JSON (``--json``): ``{"scenario", "seed", "duration_s", "steps", "wall_s", "real_time_factor",
"iterations": {"mean", "max"}, "n_traffic_vehicles", "basis", "out", "sdlp_m",
"yaw_rate_rms_rps", "on_bridge_s", "resolution_hz", "crossing_blur_hz", "lateral": {...},
"vertical": {...}, "estimator": {"name", "channel", "method", "finals", "final",
"wind_compensated", "identification"}}``; ``sdlp_m`` is the standard deviation of
``lateral_offset_m`` and ``yaw_rate_rms_rps`` the true yaw rate's RMS over the run;
``estimator`` is what the estimator node makes of the record with its defaults (welch, the car
and its wind load removed, every pass combined, as
:func:`sim_core.vbi.simulate.estimate_crossing`; ``name`` and ``channel`` say which estimator
and channel, see ``--estimator`` below); ``final`` is null when the car spent less than
``min_window_s`` on the deck); ``identification`` splits the final's peaks
(:func:`vbi_ros.results.classify_against_modes`): ``identified`` (confirmed, a lateral mode
within 5 %: the mode, its label and the error), ``unmatched`` (confirmed, no mode within 5 %)
and ``tentative`` (not confirmed: no mode, no error). Each channel holds ``band_hz``, the
largest ``peaks`` of its raw on-bridge amplitude spectrum (the paper's single FFT:
``frequency_hz``, ``amplitude``, and the nearest ``model_hz`` of the matching kind with the
``relative_error`` when it lies within 5 %, else null) and the model's frequencies in the band
(``model_hz``). A single crossing lasts ``T = L / v``: its spectrum resolves ``1 / T`` and a
mode seen by the moving car splits into ``f +- v / (2 L)`` (``crossing_blur_hz``).

``--estimator NAME`` identifies the record with another estimator of the plug-in interface
(``vbi estimators``; :mod:`sim_core.identify.plugin`), fed the record block by block as the
graph would deliver it (:func:`~sim_core.identify.plugin.record_blocks`); ``--set
KEY=VALUE`` gives its settings (a built-in's: fields of ``EstimatorConfig`` over the
defaults above; ``channel`` chooses the IMU channel). ``estimator.name`` says which ran."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vbi_ros.cli.common import CliError, CommandResult, Progress, refuse_overwrite, write_npz

if TYPE_CHECKING:
    from sim_core.vbi.simulate import CrossingResult

HELP = "run a test-car crossing offline (no ROS) and identify the bridge's frequencies"

#: Presets (and scenarios built on them) whose npz carries the displacements of eq. 3.
DISPLACEMENT_BRIDGES: tuple[str, ...] = ("simple_beam",)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--duration S`` (default: until the car has left the deck) and ``--out DIR``."""
    parser.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="simulated time, s (default: solver.duration_s, or until the car has crossed)",
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        default="simulate_out",
        help="directory for vehicle.npz (default simulate_out)",
    )
    parser.add_argument("--force", action="store_true", help="replace an existing DIR/vehicle.npz")
    parser.add_argument(
        "--estimator",
        default="estimator",
        metavar="NAME",
        help="estimator that identifies the record: a built-in or an installed plug-in "
        "(vbi estimators), or module:attribute (default estimator)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a setting of the estimator (a built-in's: fields of EstimatorConfig)",
    )


def crossing(args: argparse.Namespace, scenario: Any, progress: Progress) -> CrossingResult:
    """Validate ``--duration`` and run the crossing; shared with ``vbi plot simulate``.

    Raises:
        CliError: if ``--duration`` is not a positive, finite number of seconds.
        MemoryBudgetError: the run would not fit in the available memory (before any work).
    """
    duration = getattr(args, "duration", None)
    if duration is not None and (not math.isfinite(duration) or duration <= 0.0):
        raise CliError(f"--duration {duration!r} must be a positive number of seconds")
    from sim_core.vbi.budget import check_crossing_memory
    from sim_core.vbi.simulate import run_crossing

    check_crossing_memory(scenario, duration_s=duration)  # run_crossing checks it too: first
    progress.note(f"simulating a crossing of the {scenario.name} scenario")
    return run_crossing(scenario, duration_s=duration, progress=progress.update)


def _output_dir(text: str) -> Path:
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {text!r} exists and is not a directory")
    if not out.parent.is_dir() and not out.exists():
        raise CliError(f"--out {text!r}: parent directory {str(out.parent)!r} does not exist")
    return out


def summary(result: CrossingResult) -> dict[str, Any]:
    """The identified peaks next to the model's modes, or ``{}`` if the car never crossed."""
    import numpy as np

    from sim_core.vbi.simulate import spectral_summary

    if int(np.count_nonzero(result.on_bridge)) < 16:
        return {}
    return spectral_summary(result)


def estimator_summary(
    result: CrossingResult,
    scenario: Any,
    name: str = "estimator",
    overrides: list[str] | None = None,
) -> dict[str, Any]:
    """What the estimator node would report on this record (the built-in with its default
    settings, or ``name`` with ``overrides``): every pass's final estimate, the last one, and
    its errors against the modes of its channel.

    Raises:
        CliError: an unknown estimator or a bad setting.
        PluginError: the plug-in failed on the record.
    """
    from dataclasses import replace

    from sim_core.config import from_mapping
    from sim_core.identify import plugin
    from sim_core.vbi.simulate import default_estimator_config
    from vbi_ros.cli.estimators import factory
    from vbi_ros.cli.identify import parse_settings
    from vbi_ros.results import classify_against_modes, estimate_dict

    config = default_estimator_config(result, scenario)
    factory(name)
    settings = parse_settings(overrides or [])
    channel = str(settings.pop("channel", config.channel))
    builtin = name in plugin.BUILTINS
    if builtin:
        if channel != config.channel:  # that channel's defaults (EstimatorConfig.vertical)
            config = config.for_channel(
                channel, bridge_end_m=config.bridge_end_m, remove_vehicle=config.remove_vehicle
            )
        config = from_mapping(
            type(config), {**config.to_dict(), **settings, "channel": channel}, where="--set"
        )
        given: dict[str, Any] = config.to_dict()
        effective = plugin.builtin_config(name, config)  # paper: method window
        label = effective.method + (", car removed" if effective.removes_vehicle else "")
    else:
        config = config.replace(channel=channel)
        given = settings
        label = name
    context = replace(
        plugin.EstimatorContext.from_scenario(scenario, channel),
        bridge_start_m=config.bridge_start_m,
        bridge_end_m=config.bridge_end_m,
    )
    _, estimates = plugin.run_estimator(
        name, context, given, plugin.record_blocks(result), timeout_s=None
    )
    finals = [e for e in estimates if e.final]
    last = finals[-1] if finals else None
    modes = [
        {"index": i, "frequency_hz": float(f), "kind": k}
        for i, (f, k) in enumerate(
            zip(result.modal_frequencies_hz, result.modal_kinds, strict=True)
        )
    ]
    return {
        "name": name,
        "channel": channel,
        "method": label,
        "finals": [estimate_dict(e) for e in finals],
        "final": estimate_dict(last) if last is not None else None,
        "wind_compensated": bool(last.wind_compensated) if last is not None else False,
        "identification": classify_against_modes(
            estimate_dict(last)["peaks"] if last is not None else [], modes, channel
        ),
    }


def run(args: argparse.Namespace, scenario: Any, progress: Progress) -> CommandResult:
    """Simulate, write ``vehicle.npz``, report the spectral peaks against the modes."""
    import numpy as np

    from vbi_ros.results import classification_lines

    out = _output_dir(args.out)
    refuse_overwrite(out / "vehicle.npz", "--out", args.force)
    from vbi_ros.cli.estimators import factory

    factory(args.estimator)  # an unknown name fails before the simulation
    result = crossing(args, scenario, progress)
    with_displacements = scenario.bridge.kind in DISPLACEMENT_BRIDGES
    try:
        out.mkdir(exist_ok=True)
    except OSError as exc:
        raise CliError(f"--out {args.out!r}: cannot write: {exc.strerror or exc}") from exc
    write_npz(out / "vehicle.npz", result.arrays(with_displacements=with_displacements), "--out")
    simulated = float(result.t_s[-1] - result.t_s[0])
    data: dict[str, Any] = {
        "scenario": scenario.name,
        "seed": scenario.seed,
        "duration_s": simulated,
        "steps": int(result.iterations.size),
        "wall_s": result.wall_s,
        "real_time_factor": simulated / result.wall_s if result.wall_s > 0.0 else None,
        "iterations": {
            "mean": float(np.mean(result.iterations)) if result.iterations.size else 0.0,
            "max": int(np.max(result.iterations)) if result.iterations.size else 0,
        },
        "n_traffic_vehicles": int(result.info.get("n_traffic_vehicles", 0)),
        "basis": str(result.info.get("basis", "")),
        "out": str(out / "vehicle.npz"),
        "sdlp_m": result.sdlp_m,
        "yaw_rate_rms_rps": result.yaw_rate_rms_rps,
    }
    data.update(summary(result))
    progress.note(f"identifying the record with {args.estimator}")
    data["estimator"] = estimator_summary(result, scenario, args.estimator, args.set)
    lines = [
        f"{scenario.name}: {data['steps']} steps ({simulated:g} s simulated) in "
        f"{result.wall_s:.1f} s, {data['iterations']['mean']:.2f} vehicle solves per step "
        f"(max {data['iterations']['max']}), {data['n_traffic_vehicles']} traffic vehicles; "
        f"wrote {data['out']}",
    ]
    if getattr(scenario.test_car, "lateral", "rail") == "tyre":
        lines.append(
            f"  lane keeping: SDLP {data['sdlp_m']:.3f} m, yaw rate "
            f"{data['yaw_rate_rms_rps']:.4f} rad/s rms"
        )
    if "lateral" in data:
        lines.append(
            f"  on the bridge {data['on_bridge_s']:.1f} s: resolution "
            f"{data['resolution_hz']:.3f} Hz, crossing blur v/2L = "
            f"{data['crossing_blur_hz']:.3f} Hz"
        )
        for channel in ("lateral", "vertical"):
            entry = data[channel]
            low, high = entry["band_hz"]
            peaks = ", ".join(
                f"{p['frequency_hz']:.3f} Hz (model {p['model_hz']:.3f}, "
                f"{100.0 * p['relative_error']:+.1f} %)"
                if p["model_hz"] is not None
                else f"{p['frequency_hz']:.3f} Hz (no mode within 5 %)"
                for p in entry["peaks"]
            )
            lines.append(f"  {channel} peaks in {low:g}-{high:g} Hz: {peaks or 'none'}")
    else:
        lines.append("  the test car did not cross the deck in this run: no spectra")
    final = data["estimator"]["final"]
    if final is not None:
        wind = ", wind compensated" if data["estimator"]["wind_compensated"] else ""
        lines.append(
            f"  estimator ({data['estimator']['method']}{wind}, {final['windows_combined']} "
            f"windows from {final['passes_combined']} pass(es)):"
        )
        lines += classification_lines(data["estimator"]["identification"], indent="    ")
    return CommandResult(data=data, text="\n".join(lines))
