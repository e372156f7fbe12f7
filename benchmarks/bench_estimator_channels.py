"""Both IMU channels of a Monte Carlo of KPH runs (issue #8): lateral L1, L2 and vertical V1, V2.

For each speed, wind speed and seed, one KPH run with ``--passes`` crossings of the test car
(there and back, ``--gap-s`` between them; wind, traffic, road and IMU noise all seeded) is
simulated offline (``run_crossing``), and its streams are fed, as the ROS graph feeds the
estimator node (IMU at 200 Hz with its gyro, odometry at 50 Hz), to:

* ``estimator``: this project's estimator with its defaults (``estimate_crossing``, which
  feeds the record as the graph does), ``OnlineEstimator`` method
  ``welch`` (12 s windows averaged over the crossing and the passes before it, the car's
  own sway and roll removed through its model, ``sim_core.identify``);
* ``deck-truth``: the ceiling, an oracle for scoring only: the same estimator fed the deck's
  own motion under the car (:mod:`sim_core.campaign.deck_truth`), on either channel;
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
V2 (0.280 and 0.543 Hz on the default model) from the IMU's vertical channel, in 0.2-0.65 Hz
(below a main-span vertical mode, a pylon mode and the main span's torsion at 0.692, 0.696
and 0.754 Hz, which dominate that channel at the lane's eccentricity): ``estimator`` is
``EstimatorConfig.vertical`` (axle contact-point response with the road profile cancelled by
the two axles, :mod:`sim_core.identify.vertical_contact`), ``no-cancel`` the same without the
cancellation, ``paper`` one FFT of the raw vertical channel, ``SSI-cov`` pyOMA2 on the
cancelled stream.

The runs are the campaign ``campaigns/estimator_quality.toml`` (:mod:`sim_core.campaign`,
the same code as ``vbi campaign``), on Dask: a ``LocalCluster`` of ``--jobs`` workers, or the
cluster of ``--scheduler ADDRESS``; the options below change its grid. The rows go to
``--out DIR`` (default: a new temporary directory) as ``runs.csv`` and ``runs.jsonl``.

Run: ``python benchmarks/bench_estimator_channels.py [--seeds 10] [--passes 5]
[--speeds-kmh 72 ...] [--wind-mps 20 ...] [--channel lateral vertical] [--road-class C]
[--figure PATH] [--jobs 2] [--scheduler ADDRESS] [--out DIR [--resume]]``. Each 5-pass run
simulates about 4 minutes (20-60 s of wall time on one core).
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # before numpy: one core per worker

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from collections.abc import Callable, Mapping, Sequence  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from sim_core.campaign import Campaign, load  # noqa: E402
from sim_core.campaign.errors import CampaignError  # noqa: E402
from sim_core.campaign.execute import run_campaign  # noqa: E402
from sim_core.campaign.scoring import SPECS, ssi_available  # noqa: E402
from sim_core.campaign.summary import cells, errors_of  # noqa: E402
from sim_core.scenario import preset  # noqa: E402

CAMPAIGN = Path(__file__).resolve().parent.parent / "campaigns" / "estimator_quality.toml"
HIT_FRACTION = 0.03
TARGETS = {1: 0.015, 5: 0.005}  # issue #8: median error with one and with five passes
#: issue #8's acceptance applies to these channels.
TARGET_CHANNELS = ("lateral",)
WHEN = {0: "first", 1: "last"}

Row = Mapping[str, Any]


def campaign_for(args: argparse.Namespace, with_ssi: bool) -> Campaign:
    """``campaigns/estimator_quality.toml`` with the options' grid, channels and road."""
    grid: dict[str, Any] = {
        "seeds": {"first": args.first_seed, "count": args.seeds},
        "speed_kmh": list(args.speeds_kmh),
        "passes": [args.passes],
    }
    if args.wind_mps != [None]:
        grid["wind_mps"] = list(args.wind_mps)
    base: dict[str, Any] = {
        "preset": "kph",
        "test_car": {"return_passes": True, "pass_gap_s": args.gap_s},
    }
    if args.road_class is not None:
        base["road"] = {"roughness_class": args.road_class}
    if args.driver:  # a person at the wheel, with the approach a stop needs
        base["test_car"]["start_x_m"] = -400.0
        base["driver"] = {"enabled": True, "stop_and_go": True}
    methods = ["estimator", "deck-truth", "no-cancel", "paper"] + (["SSI-cov"] if with_ssi else [])
    score = {"channels": list(args.channel), "methods": methods}
    return load(CAMPAIGN, grid=grid, base=base, score=score)


def errors(
    rows: Sequence[Row], channel: str, method: str, which: int, mode: int
) -> NDArray[np.float64]:
    """|relative error| of the estimate nearest to mode ``mode`` (0 or 1) of ``channel``,
    per run; inf where the method gave nothing. ``which``: 0 after the first pass, 1 after
    the last."""
    return errors_of(rows, channel, method, WHEN[which], mode)


def report(rows: Sequence[Row], passes: int, channel: str, road_class: str) -> list[str]:
    """The table of one (speed, wind) group on one channel and the acceptance lines."""
    first = next(r for r in rows if r["status"] == "ok")
    spec = SPECS[channel]
    m1, m2 = first["modes_hz"][channel]
    seeds = ", ".join(str(r["seed"]) for r in rows)
    failed = [r for r in rows if r["status"] != "ok"]
    lines = [
        f"\nKPH, {first['speed_mps'] * 3.6:g} km/h, wind {first['mean_wind_mps']:g} m/s, road "
        f"class {road_class}, {channel} channel, {len(rows)} seeds ({seeds}), {passes} passes; "
        f"modes {spec.label}1 = {m1:.4f} Hz, {spec.label}2 = {m2:.4f} Hz; error = "
        f"|f - f_mode| / f_mode of the nearest of two estimates in "
        f"{spec.band_hz[0]:g}-{spec.band_hz[1]:g} Hz"
    ]
    lines += [f"  run failed: {r['key']}: {r['error']}" for r in failed]
    head = f"{'method':10s} {'passes':>6s} |" + "".join(
        f" {spec.label}{j + 1} median    p84   <3% |" for j in range(2)
    )
    lines += [head, "-" * len(head)]
    methods = [m for m in spec.methods if m in first["estimates_hz"][channel]]
    for method in methods:
        for which, count in ((0, 1), (1, passes)):
            row = f"{method:10s} {count:6d} |"
            for mode in range(2):
                e = errors(rows, channel, method, which, mode)
                finite = e[np.isfinite(e)]
                median = float(np.median(e))
                p84 = float(np.percentile(finite, 84)) if finite.size else float("inf")
                hits = 100 * np.mean(e < HIT_FRACTION)
                row += f" {100 * median:8.2f}% {100 * p84:6.2f}% {hits:4.0f}% |"
            lines.append(row)
    if channel not in TARGET_CHANNELS:
        return lines
    for count, target in TARGETS.items():
        which = 0 if count == 1 else 1
        if count != 1 and count != passes:
            continue
        for mode in range(2):
            median = float(np.median(errors(rows, channel, "estimator", which, mode)))
            verdict = "met" if median < target else "NOT met"
            lines.append(
                f"  acceptance (issue #8): L{mode + 1}, {count} pass(es): median "
                f"{100 * median:.2f} % against < {100 * target:g} %: {verdict}"
            )
    return lines


def figure(rows: Sequence[Row], passes: int, channel: str, path: Path) -> None:
    """Error distributions per method, mode and pass count, as strips (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec = SPECS[channel]
    first = next(r for r in rows if r["status"] == "ok")
    methods = [m for m in spec.methods if m in first["estimates_hz"][channel]]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    rng = np.random.default_rng(0)
    for mode, ax in enumerate(axes):
        labels = []
        for k, (method, which) in enumerate((m, w) for m in methods for w in (0, 1)):
            e = 100 * errors(rows, channel, method, which, mode)
            e = np.where(np.isfinite(e), e, 100.0)
            x = k + 0.15 * rng.uniform(-1, 1, e.size)
            ax.plot(
                x, np.maximum(e, 1e-3), "o", ms=4, alpha=0.7, color="C0" if which == 0 else "C1"
            )
            ax.plot([k - 0.3, k + 0.3], [np.median(e)] * 2, "k-", lw=2)
            labels.append(f"{method}\n{1 if which == 0 else passes} pass{'es' if which else ''}")
        if channel in TARGET_CHANNELS:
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
        ax.set_title(f"{spec.label}{mode + 1} = {first['modes_hz'][channel][mode]:.3f} Hz")
        ax.grid(True, which="both", axis="y", alpha=0.3)
    axes[0].set_ylabel("|f - f_mode| / f_mode (%)")
    fig.suptitle(
        f"KPH, {first['speed_mps'] * 3.6:g} km/h, wind {first['mean_wind_mps']:g} m/s, "
        f"{channel} channel: {len(rows)} seeds, median as bar",
        fontsize=9,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def progress(done: int, total: int, failed: int) -> None:
    """One line per finished run on stderr."""
    extra = f", {failed} failed" if failed else ""
    print(f"  {done}/{total} runs{extra}", file=sys.stderr, flush=True)


def ssi_checked() -> bool:
    """Whether pyOMA2 is there (a line says so when it is not)."""
    if ssi_available():
        return True
    print("pyoma2 is not installed: the SSI-cov rows are skipped (pip install pyoma-2==1.4.3)")
    return False


def run_on_dask(
    campaign: Campaign,
    args: argparse.Namespace,
    prefix: str,
    report: Callable[[int, int, int], None] | None = None,
) -> tuple[Any, Path]:
    """Run ``campaign`` with the options ``--out`` (default: a new temporary folder named
    ``prefix``...), ``--scheduler``, ``--jobs`` and ``--resume``, its progress to ``report``
    (default :func:`progress`); its result and folder. A campaign that cannot run (e.g.
    ``--resume`` of another campaign's folder) ends the script with its one line, exit
    status 2."""
    out = args.out or Path(tempfile.mkdtemp(prefix=prefix))
    try:
        done = run_campaign(
            campaign,
            out,
            scheduler=args.scheduler,
            workers=max(args.jobs, 1),
            resume=args.resume,
            progress=progress if report is None else report,
        )
    except CampaignError as exc:
        print(f"{Path(sys.argv[0]).name}: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    return done, out


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the options, run the campaign and print one table per speed and wind."""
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
    parser.add_argument(
        "--driver",
        action="store_true",
        help="a person drives (+-10 %% speed and a stop-and-go on every approach from 400 m "
        "back: sim_core.vehicle.driver)",
    )
    parser.add_argument("--jobs", type=int, default=2, help="LocalCluster workers")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler")
    parser.add_argument(
        "--out", type=Path, help="campaign directory (default: a new temporary one)"
    )
    parser.add_argument("--resume", action="store_true", help="continue the campaign in --out")
    parser.add_argument(
        "--figure",
        type=Path,
        help="write the first group's figure here (one per channel: PATH, PATH_vertical)",
    )
    args = parser.parse_args([] if argv is None and __name__ != "__main__" else argv)
    campaign = campaign_for(args, ssi_checked())
    done, out = run_on_dask(campaign, args, "bench_estimator_channels_")
    road = args.road_class or preset("kph").road.roughness_class
    figure_path = args.figure
    for group in cells(campaign, done.rows).values():
        if not any(r["status"] == "ok" for r in group):
            print(f"\nevery run of {group[0]['cell']} failed: {group[0]['error']}")
            continue
        for channel in args.channel:
            print("\n".join(report(group, args.passes, channel, road)))
        if figure_path is not None:
            for k, channel in enumerate(args.channel):
                path = figure_path
                if k:
                    path = path.with_name(f"{path.stem}_{channel}{path.suffix}")
                figure(group, args.passes, channel, path)
                print(f"  figure: {path}")
            figure_path = None
    print(
        f"  ({done.wall_s:.0f} s wall for {len(done.rows) - done.skipped} runs on "
        f"{done.workers} workers; rows in {out})"
    )


if __name__ == "__main__":
    main()
