"""How well L1 and L2 are identified from the car, with its model perturbed (issue #17).

The campaign ``campaigns/estimator_wind.toml`` (:mod:`sim_core.campaign`, the code of ``vbi
campaign``, on Dask): KPH at 72 km/h in the preset's 20 m/s cross wind, ``--passes`` crossings
there and back per run (10 by default), ``--seeds`` seeds (50 by default). Each run's streams
are fed, as the ROS graph feeds the estimator node, to

* ``estimator``: this project's estimator (welch windows averaged over the passes, the car's
  sway and roll removed through its model, and its response to the wind on its body taken
  out with the roof anemometer: :mod:`sim_core.identify.wind_compensation`);
* ``deck-truth``: the ceiling, an oracle for scoring only: the same estimator fed the deck's
  own motion under the car (no car, no sensor errors: :mod:`sim_core.campaign.deck_truth`);
* ``no-wind``: the same without the wind compensation;
* ``paper``: the paper's single FFT of one crossing's raw lateral channel ("N passes": the
  N-th crossing alone);
* ``SSI-cov``: pyOMA2's covariance-driven SSI on the car-removed stream, poles of N passes
  pooled (its two clusters count as confirmed);

with the estimator's car model **perturbed** (mass +-5 %, suspension stiffness +-15 %,
damping +-30 %, uniform, seeded per run: :mod:`sim_core.identify.nominal_car`; the
aerodynamic coefficients are not used by the estimator, so their +-30 % does not act) and
**exact**. After N = 1, 2, 5, 10 (and 20 with ``--passes 20``) passes it reports per mode

* the error ``|f - f_mode| / f_mode`` of the peak nearest the mode among the final estimate's
  peaks (confirmed or tentative; no peak: infinite): median and 10th-90th percentiles;
* the detection rate: a *confirmed* peak within 5 % of the mode;

and the share of final estimates holding a confirmed peak that matches no lateral mode of the
model within 5 % (a false confirmation). Truth: the run's own model modes. Then the
acceptance of issue #17 (perturbed model): L1 median error <= 1.5 % after one pass and <=
0.5 % after five; L2 detected in >= 80 % of seeds after ten with a median error <= 2 %; false
confirmations <= 5 % of final estimates.

``--figure PATH`` draws the error and the detection rate against the number of passes.
``--sensors ideal`` runs the ideal sensors instead of the field ones (docs/sensors.md);
``--no-ssi`` leaves SSI-cov out (the slowest method to score).
``--driver`` runs ``campaigns/estimator_driver.toml`` instead: the same, with the test car
driven by a person (a seeded +-10 % slow speed variation and a stop-and-go on every approach,
:mod:`sim_core.vehicle.driver`).
``--out DIR`` keeps the rows (``--resume`` continues a campaign there; with every run done,
the tables are made from the rows without simulating). Each 10-pass run simulates 440 s
(about 25 s of wall time on one core, scoring included); the 50 take about 11 minutes on two
workers.

Run: ``python benchmarks/bench_estimator_quality.py [--seeds 50] [--passes 10] [--jobs 2]
[--sensors field|ideal]
[--scheduler ADDRESS] [--out DIR [--resume]] [--figure PATH] [--driver | --tyres]``.
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # before numpy: one core per worker

import argparse  # noqa: E402
import sys  # noqa: E402
from collections.abc import Mapping, Sequence  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from sim_core.campaign import Campaign, load  # noqa: E402
from sim_core.campaign.leaderboard import PassStats, StatKey, pass_statistics  # noqa: E402
from sim_core.campaign.metrics import percentile  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_estimator_channels import run_on_dask, ssi_checked  # noqa: E402

CAMPAIGNS = Path(__file__).resolve().parent.parent / "campaigns"
CAMPAIGN = CAMPAIGNS / "estimator_wind.toml"
#: The same with a person driving (``--driver``): +-10 % and a stop on every approach.
DRIVER_CAMPAIGN = CAMPAIGNS / "estimator_driver.toml"
TYRES_CAMPAIGN = CAMPAIGNS / "estimator_tyres.toml"
PASS_COUNTS = (1, 2, 5, 10, 20)
#: A confirmed peak within this fraction of a mode detects it (vbi_ros.results.MATCH_FRACTION).
DETECT_FRACTION = 0.05
METHODS = ("estimator", "deck-truth", "no-wind", "paper", "SSI-cov")
MODELS = ("perturbed", "exact")

Row = Mapping[str, Any]


def campaign_for(args: argparse.Namespace, with_ssi: bool) -> Campaign:
    """The campaign file with the options' seeds and passes."""
    counts = [n for n in PASS_COUNTS if n <= args.passes]
    methods = [m for m in METHODS if with_ssi or m != "SSI-cov"]
    return load(
        TYRES_CAMPAIGN if args.tyres else DRIVER_CAMPAIGN if args.driver else CAMPAIGN,
        base={"sensors": {"realism": args.sensors}},
        grid={
            "seeds": {"first": args.first_seed, "count": args.seeds},
            "speed_kmh": [72.0],
            "passes": [args.passes],
        },
        score={
            "channels": ["lateral"],
            "methods": methods,
            "hit_fraction": DETECT_FRACTION,
            "pass_counts": counts,
            "car_models": list(MODELS),
        },
    )


def lateral_modes_hz(band_hz: tuple[float, float] = (0.3, 2.0)) -> NDArray[np.float64]:
    """Every lateral mode of the KPH model in the band (the truth of a false confirmation)."""
    from sim_core.bridges import build_bridge
    from sim_core.scenario import preset

    scenario = preset("kph")
    modes = build_bridge(scenario.bridge).modes(scenario.solver.n_modes)
    freqs = np.asarray(modes.frequencies_hz, dtype=np.float64)
    kinds = np.asarray(modes.kinds)
    lateral = freqs[kinds == "lateral"]
    return lateral[(lateral >= band_hz[0]) & (lateral <= band_hz[1])]


def statistics(rows: Sequence[Row], lateral_hz: NDArray[np.float64]) -> dict[StatKey, PassStats]:
    """(model, method, N) -> per mode errors, detections and the false-confirmation share
    (:func:`sim_core.campaign.leaderboard.pass_statistics`, what ``report.html`` shows),
    with every lateral mode of the model in the band as the truth of a false confirmation."""
    return pass_statistics(rows, "lateral", DETECT_FRACTION, lambda row: list(lateral_hz))


def pct(value: float) -> str:
    """A percentage, or '-' for an error of no peak."""
    return f"{100 * value:6.2f}%" if value < 1e8 else "     - "


def report(stats: Mapping[StatKey, PassStats], seeds: int) -> list[str]:
    """The tables (one per car model) and the acceptance lines."""
    lines = []
    for model in MODELS:
        keys = sorted(
            (k for k in stats if k[0] == model), key=lambda k: (METHODS.index(k[1]), k[2])
        )
        if not keys:
            continue
        lines.append(
            f"\nestimator's car model: {model}; {seeds} seeds; error of the nearest peak "
            "(median, 10-90 %), detection = a confirmed peak within 5 %, false = a final "
            "estimate with a confirmed peak matching no lateral mode"
        )
        head = (
            f"{'method':10s} {'passes':>6s} | {'L1 median':>9s} {'10-90 %':>17s} {'det':>4s} | "
            f"{'L2 median':>9s} {'10-90 %':>17s} {'det':>4s} | {'false':>5s}"
        )
        lines += [head, "-" * len(head)]
        for key in keys:
            s = stats[key]
            text = f"{key[1]:10s} {key[2]:6d} |"
            for j in range(2):
                e = s.errors[:, j]
                text += (
                    f" {pct(percentile(e, 50)):>9s} {pct(percentile(e, 10))}-"
                    f"{pct(percentile(e, 90))} {100 * np.mean(s.hits[:, j]):3.0f}% |"
                )
            text += f" {100 * np.mean(s.false):4.0f}%"
            lines.append(text)
    lines.append("")
    lines += acceptance(stats)
    return lines


def acceptance(stats: Mapping[StatKey, PassStats]) -> list[str]:
    """Issue #17's targets on the perturbed model, each met or not, from the tables."""
    lines = []

    def get(n: int) -> PassStats | None:
        return stats.get(("perturbed", "estimator", n))

    checks: list[tuple[int, str, Any]] = [
        (
            1,
            "L1 median error after 1 pass <= 1.5 %",
            lambda s: percentile(s.errors[:, 0], 50) <= 0.015,
        ),
        (
            5,
            "L1 median error after 5 passes <= 0.5 %",
            lambda s: percentile(s.errors[:, 0], 50) <= 0.005,
        ),
        (
            10,
            "L2 detected in >= 80 % of seeds after 10 passes",
            lambda s: np.mean(s.hits[:, 1]) >= 0.8,
        ),
        (
            10,
            "L2 median error after 10 passes <= 2 %",
            lambda s: percentile(s.errors[:, 1], 50) <= 0.02,
        ),
    ]
    for n, text, test in checks:
        s = get(n)
        lines.append(
            f"  acceptance (issue #17): {text}: "
            + ("not measured (too few passes)" if s is None else ("met" if test(s) else "NOT met"))
        )
    worst = max(
        (float(np.mean(s.false)) for k, s in stats.items() if k[:2] == ("perturbed", "estimator")),
        default=None,
    )
    if worst is not None:
        lines.append(
            "  acceptance (issue #17): false confirmations <= 5 % of final estimates (worst "
            f"pass count {100 * worst:.0f} %): " + ("met" if worst <= 0.05 else "NOT met")
        )
    return lines


def figure(
    stats: Mapping[StatKey, PassStats],
    seeds: int,
    path: Path,
    *,
    driven: bool = False,
    sensors: str = "field",
) -> None:
    """Median error (10-90 % band) and detection rate against the number of passes
    (deck-truth: the ceiling, the estimator fed the deck's motion under the car)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    colours = {m: f"C{k}" for k, m in enumerate(METHODS)}
    targets = {0: {1: 0.015, 5: 0.005}, 1: {10: 0.02}}
    for j, label in enumerate(("L1", "L2")):
        err_ax, det_ax = axes[0, j], axes[1, j]
        for model, style in (("perturbed", "-"), ("exact", ":")):
            for method in METHODS:
                keys = sorted(k for k in stats if k[0] == model and k[1] == method)
                if not keys:
                    continue
                n = np.array([k[2] for k in keys])
                e = [stats[k].errors[:, j] for k in keys]
                median = np.array([percentile(x, 50) for x in e])
                name = f"{method} ({model})"
                err_ax.plot(
                    n,
                    100 * np.minimum(median, 1.0),
                    style,
                    marker="o",
                    color=colours[method],
                    label=name,
                )
                if model == "perturbed":
                    lo = np.array([percentile(x, 10) for x in e])
                    hi = np.array([percentile(x, 90) for x in e])
                    err_ax.fill_between(
                        n,
                        100 * np.minimum(lo, 1.0),
                        100 * np.minimum(hi, 1.0),
                        color=colours[method],
                        alpha=0.12,
                    )
                det = [100 * np.mean(stats[k].hits[:, j]) for k in keys]
                det_ax.plot(n, det, style, marker="o", color=colours[method], label=name)
        for count, target in targets[j].items():
            err_ax.plot([count], [100 * target], "k*", ms=12)
        if j == 1:
            det_ax.axhline(80.0, color="k", lw=0.8, ls="--")
        err_ax.set_yscale("log")
        err_ax.set_ylabel(f"{label}: |f - f_mode| / f_mode (%)")
        err_ax.set_title(f"{label}: median error, 10-90 % band (perturbed model)", fontsize=9)
        det_ax.set_ylabel(f"{label}: detected (%)")
        det_ax.set_xlabel("passes")
        det_ax.set_ylim(-5, 105)
        for ax in (err_ax, det_ax):
            ax.set_xscale("log")
            ax.set_xticks(list(PASS_COUNTS), [str(p) for p in PASS_COUNTS])
            ax.grid(True, which="both", alpha=0.3)
    axes[1, 0].legend(fontsize=7, loc="center right")
    speed = "72 km/h set, +-10 % and stop-and-go" if driven else "72 km/h"
    fig.suptitle(
        f"KPH, {speed}, 20 m/s cross wind, {sensors} sensors: {seeds} seeds\nsolid: the "
        "estimator's car model perturbed, dotted: exact; deck-truth: the oracle ceiling (the "
        "deck's motion under the car); stars: issue #17's targets",
        fontsize=9,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the options, run (or resume) the campaign, print the tables and the verdicts."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--seeds", type=int, default=50, help="runs (seeds)")
    parser.add_argument("--first-seed", type=int, default=1)
    parser.add_argument("--passes", type=int, default=10, help="passes per run (<= 20 scored)")
    parser.add_argument("--jobs", type=int, default=2, help="LocalCluster workers")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler")
    parser.add_argument("--out", type=Path, help="campaign directory (default: a new one)")
    parser.add_argument("--resume", action="store_true", help="continue the campaign in --out")
    parser.add_argument("--figure", type=Path, help="write the figure here (PNG)")
    parser.add_argument("--no-ssi", action="store_true", help="leave pyOMA2's SSI-cov out")
    parser.add_argument(
        "--sensors",
        choices=("field", "ideal"),
        default="field",
        help="the car's sensors (sensors.realism, docs/sensors.md; default field)",
    )
    parser.add_argument(
        "--driver",
        action="store_true",
        help="a person drives: campaigns/estimator_driver.toml's +-10 %% speed variation and "
        "stop-and-go (sim_core.vehicle.driver)",
    )
    parser.add_argument(
        "--tyres",
        action="store_true",
        help="the car and the trucks on tyres with lane-keeping drivers: "
        "campaigns/estimator_tyres.toml",
    )
    args = parser.parse_args([] if argv is None and __name__ != "__main__" else argv)
    campaign = campaign_for(args, not args.no_ssi and ssi_checked())
    done, out = run_on_dask(campaign, args, "bench_estimator_quality_")
    rows = list(done.rows.values())
    failed = [r for r in rows if r["status"] != "ok"]
    for row in failed:
        print(f"  run failed: {row['key']}: {row['error']}")
    stats = statistics(rows, lateral_modes_hz())
    seeds = len(rows) - len(failed)
    print("\n".join(report(stats, seeds)))
    if args.figure is not None and stats:
        figure(stats, seeds, args.figure, driven=args.driver, sensors=args.sensors)
        print(f"  figure: {args.figure}")
    print(
        f"  ({done.wall_s:.0f} s wall for {len(done.rows) - done.skipped} runs on "
        f"{done.workers} workers; rows in {out})"
    )


if __name__ == "__main__":
    main()
