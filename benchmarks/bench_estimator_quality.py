"""How well the lateral frequencies are identified: a Monte Carlo of KPH runs (issue #8).

For each speed, wind speed and seed, one KPH run with ``--passes`` crossings of the test car
(there and back, ``--gap-s`` between them; wind, traffic, road and IMU noise all seeded) is
simulated offline (``run_crossing``), and its streams are fed, as the ROS graph feeds the
estimator node (IMU at 200 Hz with its gyro, odometry at 50 Hz), to:

* ``estimator``: this project's estimator with its defaults (``estimate_crossing``, which
  feeds the record as the graph does), ``OnlineEstimator`` method
  ``welch`` (12 s windows averaged over the crossing and the passes before it, the car's
  own sway and roll removed through its model, ``sim_core.identify``);
* ``paper``: the paper's method, one Hann-windowed FFT of one crossing's raw lateral IMU
  channel (``OnlineEstimator`` method ``window``; "N passes" is its estimate of the N-th
  crossing alone: the method does not combine crossings);
* ``SSI-cov``: pyOMA2 1.4.3 covariance-driven stochastic subspace identification, the
  reference operational modal analysis method, on the same on-bridge streams after the same
  vehicle removal (single channel, decimated to 20 Hz, 80 block rows, orders up to 60,
  relaxed hard criteria as PEERS.md advises); its estimates are the two most populated
  clusters of stable poles in the band, with the poles of every pass pooled for N passes.
  Skipped with a message when pyoma2 is missing.

Each method reports two frequencies in 0.3-2 Hz after the first pass and after the N-th;
the error of a mode is that of the estimate nearest to it, ``|f - f_mode| / f_mode``, with
the modal frequencies of the run's own bridge model as truth. The table gives per mode the
median and the 84th percentile of the error over the seeds and the share within 3 %. The
acceptance of issue #8 (median below 1.5 % with one pass and 0.5 % with five, for L1 and
L2) is printed as met or not, from these numbers.

By default both channels are scored from the same runs (``--channel lateral`` or
``--channel vertical`` for one): the vertical one scores the first two **vertical** modes V1,
V2 from the IMU's vertical channel, in 0.2-0.65 Hz (below the pylon and torsional modes at
0.70-0.74 Hz, which dominate that channel at the lane's eccentricity): ``estimator`` is
``EstimatorConfig.vertical`` (axle contact-point response with the road profile cancelled by
the two axles, :mod:`sim_core.identify.vertical_contact`), ``no-cancel`` the same without the
cancellation, ``paper`` one FFT of the raw vertical channel, ``SSI-cov`` pyOMA2 on the
cancelled stream.

Run: ``python benchmarks/bench_estimator_quality.py [--seeds 10] [--passes 5]
[--speeds-kmh 72 ...] [--wind-mps 20 ...] [--channel lateral vertical] [--road-class C]
[--figure PATH] [--jobs 2]``. Each 5-pass run simulates about 4 minutes (20-60 s of wall
time on one core).
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # before numpy: one core per job

import argparse  # noqa: E402
import logging  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from sim_core.identify.tracker import (  # noqa: E402
    CHANNEL_AXIS,
    CONTACT_MODEL,
    Estimate,
    EstimatorConfig,
    contact_response,
)
from sim_core.scenario import Scenario, preset  # noqa: E402
from sim_core.vbi.simulate import estimate_crossing, run_crossing  # noqa: E402

HIT_FRACTION = 0.03
SSI_RATE_HZ = 20.0
SSI_BLOCK_ROWS = 80
SSI_MAX_ORDER = 60
TARGETS = {1: 0.015, 5: 0.005}  # issue #8: median error with one and with five passes


@dataclass(frozen=True)
class ChannelSpec:
    """What is scored on one IMU channel: the modes, the band, the methods."""

    kind: str  # modal kind of the two scored modes
    label: str  # "L" or "V"
    band_hz: tuple[float, float]
    methods: tuple[str, ...]
    targets: bool  # issue #8's acceptance applies


SPECS = {
    "lateral": ChannelSpec("lateral", "L", (0.3, 2.0), ("estimator", "paper", "SSI-cov"), True),
    "vertical": ChannelSpec(
        "vertical", "V", (0.2, 0.65), ("estimator", "no-cancel", "paper", "SSI-cov"), False
    ),
}


@dataclass(frozen=True)
class Run:
    """The estimates of one run, per channel: method -> (after pass 1, after pass N), each
    two frequencies; and the channel's two modes."""

    speed_kmh: float
    wind_mps: float
    seed: int
    modes_hz: dict[str, tuple[float, float]]
    estimates: dict[str, dict[str, tuple[list[float], list[float]]]]
    wall_s: float


def scenario_for(
    seed: int,
    speed_kmh: float,
    wind_mps: float | None,
    passes: int,
    gap_s: float,
    road_class: str | None = None,
) -> Scenario:
    """The KPH preset with the run's seed, car speed, wind speed, passes and road class."""
    base = preset("kph")
    car = base.test_car.replace(
        speed_mps=speed_kmh / 3.6, passes=passes, return_passes=True, pass_gap_s=gap_s
    )
    wind = base.wind if wind_mps is None else base.wind.replace(mean_speed_mps=wind_mps)
    road = base.road if road_class is None else base.road.replace(roughness_class=road_class)
    return base.replace(seed=seed, test_car=car, wind=wind, road=road)


def channel_config(channel: str, deck_length_m: float) -> EstimatorConfig:
    """The estimator's defaults for the channel (``EstimatorConfig.for_channel``, the
    vertical band being the one scored here), over the run's deck."""
    return EstimatorConfig.for_channel(channel, bridge_end_m=deck_length_m)


def _finals(estimates: list[Estimate], passes: int) -> tuple[list[float], list[float]]:
    finals = [e for e in estimates if e.final]
    if len(finals) < passes:
        raise RuntimeError(f"{len(finals)} final estimates for {passes} passes")
    return (
        [p.frequency_hz for p in finals[0].peaks],
        [p.frequency_hz for p in finals[passes - 1].peaks],
    )


def _ssi_available() -> bool:
    try:
        os.environ.setdefault("TQDM_DISABLE", "1")
        logging.getLogger("pyoma2").setLevel(logging.WARNING)
        import pyoma2  # noqa: F401
    except ImportError:
        return False
    logging.disable(logging.INFO)  # pyoma2 logs at INFO on import and on every run
    return True


def ssi_poles(
    signal: NDArray[np.float64], rate_hz: float, band_hz: tuple[float, float]
) -> NDArray[np.float64]:
    """Frequencies of the stable SSI-cov poles in the band, Hz (any order)."""
    import warnings

    from pyoma2.algorithms import SSI
    from pyoma2.setup import SingleSetup
    from scipy.signal import decimate

    factor = round(rate_hz / SSI_RATE_HZ)
    y = signal - signal.mean()
    while factor > 1:  # decimate in steps of at most about 10 (scipy's advice)
        step = next((s for s in (10, 8, 5, 4, 3, 2) if factor % s == 0), factor)
        y = decimate(y, step, zero_phase=True)
        factor //= step
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = SingleSetup(y[:, None], SSI_RATE_HZ)
        alg = SSI(
            name="ssi",
            method="cov",
            br=SSI_BLOCK_ROWS,
            ordmax=SSI_MAX_ORDER,
            hc={"xi_max": 0.2, "mpc_lim": None, "mpd_lim": None, "CoV_max": None},
        )
        setup.add_algorithms(alg)
        setup.run_by_name("ssi")
    result = alg.result
    if result is None or result.Fn_poles is None or result.Lab is None:
        return np.zeros(0)
    fn = np.asarray(result.Fn_poles, dtype=np.float64)
    stable = np.asarray(result.Lab) == 1
    return fn[stable & np.isfinite(fn) & (fn >= band_hz[0]) & (fn <= band_hz[1])]


def ssi_estimates(poles_hz: NDArray[np.float64]) -> list[float]:
    """The medians of the two most populated clusters (relative gaps below 1 %), Hz."""
    f = np.sort(poles_hz)
    if f.size == 0:
        return []
    clusters = np.split(f, np.flatnonzero(np.diff(f) / f[:-1] > 0.01) + 1)
    clusters.sort(key=lambda c: -c.size)
    return sorted(float(np.median(c)) for c in clusters[:2])


def one_run(
    args: tuple[int, float, float | None, int, float, bool, tuple[str, ...], str | None],
) -> Run:
    """Simulate one run and apply every method of every channel to it."""
    seed, speed_kmh, wind_mps, passes, gap_s, with_ssi, channels, road_class = args
    start = time.perf_counter()
    scenario = scenario_for(seed, speed_kmh, wind_mps, passes, gap_s, road_class)
    result = run_crossing(scenario)
    kinds = np.array(result.modal_kinds)
    rate = 1.0 / float(np.median(np.diff(result.t_s)))
    modes: dict[str, tuple[float, float]] = {}
    estimates: dict[str, dict[str, tuple[list[float], list[float]]]] = {}
    for channel in channels:
        spec = SPECS[channel]
        of_kind = result.modal_frequencies_hz[kinds == spec.kind]
        modes[channel] = (float(of_kind[0]), float(of_kind[1]))
        config = channel_config(channel, result.deck_length_m)
        found = {"estimator": _finals(estimate_crossing(result, scenario, config), passes)}
        if "no-cancel" in spec.methods:
            plain = config.replace(cancel_roughness=False)
            found["no-cancel"] = _finals(estimate_crossing(result, scenario, plain), passes)
        paper = config.replace(method="window")
        found["paper"] = _finals(estimate_crossing(result, scenario, paper), passes)
        if with_ssi:
            poles = [
                ssi_poles(_contact(result, scenario, channel, p, rate), rate, spec.band_hz)
                for p in range(passes)
            ]
            found["SSI-cov"] = (ssi_estimates(poles[0]), ssi_estimates(np.concatenate(poles)))
        estimates[channel] = found
    return Run(
        speed_kmh,
        wind_mps or scenario.wind.mean_speed_mps,
        seed,
        modes,
        estimates,
        time.perf_counter() - start,
    )


def _contact(
    result: Any, scenario: Scenario, channel: str, pass_index: int, rate_hz: float
) -> NDArray[np.float64]:
    """One pass's on-bridge stream with the car removed, as the estimator analyses it (for
    SSI-cov): the lateral contact response, or the vertical one with the road cancelled."""
    on = result.on_bridge & (result.pass_index == pass_index)
    return contact_response(
        result.imu_specific_force_mps2[on, CHANNEL_AXIS[channel]],
        result.imu_angular_velocity_rps[on],
        rate_hz,
        CONTACT_MODEL[channel].from_scenario(scenario),
        speed_mps=scenario.test_car.speed_mps,
    )


def errors(
    runs: Sequence[Run], channel: str, method: str, which: int, mode: int
) -> NDArray[np.float64]:
    """|relative error| of the estimate nearest to mode ``mode`` (0 or 1) of ``channel``,
    per run; inf where the method gave nothing. ``which``: 0 after the first pass, 1 after
    the last."""
    out = []
    for run in runs:
        found = np.asarray(run.estimates[channel][method][which], dtype=np.float64)
        truth = run.modes_hz[channel][mode]
        out.append(float(np.min(np.abs(found - truth)) / truth) if found.size else np.inf)
    return np.asarray(out)


def report(runs: Sequence[Run], passes: int, channel: str, road_class: str) -> list[str]:
    """The table of one (speed, wind) group on one channel and the acceptance lines."""
    first = runs[0]
    spec = SPECS[channel]
    m1, m2 = first.modes_hz[channel]
    lines = [
        f"\nKPH, {first.speed_kmh:g} km/h, wind {first.wind_mps:g} m/s, road class "
        f"{road_class}, {channel} channel, {len(runs)} seeds "
        f"({', '.join(str(r.seed) for r in runs)}), {passes} passes; modes {spec.label}1 = "
        f"{m1:.4f} Hz, {spec.label}2 = {m2:.4f} Hz; error = |f - f_mode| / f_mode of the "
        f"nearest of two estimates in {spec.band_hz[0]:g}-{spec.band_hz[1]:g} Hz"
    ]
    head = f"{'method':10s} {'passes':>6s} |" + "".join(
        f" {spec.label}{j + 1} median    p84   <3% |" for j in range(2)
    )
    lines += [head, "-" * len(head)]
    methods = [m for m in spec.methods if m in first.estimates[channel]]
    for method in methods:
        for which, count in ((0, 1), (1, passes)):
            row = f"{method:10s} {count:6d} |"
            for mode in range(2):
                e = errors(runs, channel, method, which, mode)
                finite = e[np.isfinite(e)]
                median = float(np.median(e))
                p84 = float(np.percentile(finite, 84)) if finite.size else float("inf")
                hits = 100 * np.mean(e < HIT_FRACTION)
                row += f" {100 * median:8.2f}% {100 * p84:6.2f}% {hits:4.0f}% |"
            lines.append(row)
    if not spec.targets:
        return lines
    for count, target in TARGETS.items():
        which = 0 if count == 1 else 1
        if count != 1 and count != passes:
            continue
        for mode in range(2):
            median = float(np.median(errors(runs, channel, "estimator", which, mode)))
            verdict = "met" if median < target else "NOT met"
            lines.append(
                f"  acceptance (issue #8): L{mode + 1}, {count} pass(es): median "
                f"{100 * median:.2f} % against < {100 * target:g} %: {verdict}"
            )
    return lines


def figure(runs: Sequence[Run], passes: int, channel: str, path: Path) -> None:
    """Error distributions per method, mode and pass count, as strips (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec = SPECS[channel]
    methods = [m for m in spec.methods if m in runs[0].estimates[channel]]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    rng = np.random.default_rng(0)
    for mode, ax in enumerate(axes):
        labels = []
        for k, (method, which) in enumerate((m, w) for m in methods for w in (0, 1)):
            e = 100 * errors(runs, channel, method, which, mode)
            e = np.where(np.isfinite(e), e, 100.0)
            x = k + 0.15 * rng.uniform(-1, 1, e.size)
            ax.plot(
                x, np.maximum(e, 1e-3), "o", ms=4, alpha=0.7, color="C0" if which == 0 else "C1"
            )
            ax.plot([k - 0.3, k + 0.3], [np.median(e)] * 2, "k-", lw=2)
            labels.append(f"{method}\n{1 if which == 0 else passes} pass{'es' if which else ''}")
        if spec.targets:
            for count, target in TARGETS.items():
                ax.axhline(
                    100 * target,
                    color="C3" if count == 1 else "C2",
                    ls="--",
                    lw=1,
                    label=f"target, {count} pass{'es' if count > 1 else ''}",
                )
            axes[0].legend(fontsize=7, loc="upper left")
        ax.set_yscale("log")
        ax.set_xticks(range(len(labels)), labels, fontsize=7)
        ax.set_title(f"{spec.label}{mode + 1} = {runs[0].modes_hz[channel][mode]:.3f} Hz")
        ax.grid(True, which="both", axis="y", alpha=0.3)
    axes[0].set_ylabel("|f - f_mode| / f_mode (%)")
    first = runs[0]
    fig.suptitle(
        f"KPH, {first.speed_kmh:g} km/h, wind {first.wind_mps:g} m/s, {channel} channel: "
        f"{len(runs)} seeds, median as bar",
        fontsize=9,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the options, run the Monte Carlo and print one table per speed and wind."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--seeds", type=int, default=10, help="runs per speed and wind")
    parser.add_argument("--first-seed", type=int, default=1)
    parser.add_argument("--passes", type=int, default=5)
    parser.add_argument("--gap-s", type=float, default=20.0, help="time between passes, s")
    parser.add_argument("--speeds-kmh", type=float, nargs="+", default=[72.0])
    parser.add_argument(
        "--wind-mps",
        type=float,
        nargs="+",
        default=[None],
        help="mean wind speeds (default: the preset's)",
    )
    parser.add_argument(
        "--channel",
        nargs="+",
        default=list(SPECS),
        choices=tuple(SPECS),
        help="IMU channels to score (from the same runs; default both)",
    )
    parser.add_argument(
        "--road-class", default=None, help="ISO 8608 class of the road (default: the preset's)"
    )
    parser.add_argument("--jobs", type=int, default=2, help="runs in parallel")
    parser.add_argument(
        "--figure",
        type=Path,
        help="write the first group's figure here (one per channel: PATH, PATH_vertical)",
    )
    args = parser.parse_args([] if argv is None and __name__ != "__main__" else argv)
    with_ssi = _ssi_available()
    if not with_ssi:
        print("pyoma2 is not installed: the SSI-cov rows are skipped (pip install pyoma-2==1.4.3)")
    for speed in args.speeds_kmh:
        for wind in args.wind_mps:
            jobs = [
                (
                    seed,
                    speed,
                    wind,
                    args.passes,
                    args.gap_s,
                    with_ssi,
                    tuple(args.channel),
                    args.road_class,
                )
                for seed in range(args.first_seed, args.first_seed + args.seeds)
            ]
            start = time.perf_counter()
            with ProcessPoolExecutor(max_workers=max(args.jobs, 1)) as pool:
                runs = []
                for run in pool.map(one_run, jobs):
                    runs.append(run)
                    print(
                        f"  {speed:g} km/h, seed {run.seed}: {run.wall_s:.1f} s",
                        file=sys.stderr,
                        flush=True,
                    )
            road = args.road_class or preset("kph").road.roughness_class
            for channel in args.channel:
                print("\n".join(report(runs, args.passes, channel, road)))
            print(f"  ({time.perf_counter() - start:.0f} s wall for the group)")
            if args.figure is not None:
                for k, channel in enumerate(args.channel):
                    path = args.figure
                    if k:
                        path = path.with_name(f"{path.stem}_{channel}{path.suffix}")
                    figure(runs, args.passes, channel, path)
                    print(f"  figure: {path}")
                args.figure = None


if __name__ == "__main__":
    main()
