"""Change detection (issue #8): does the drive-by estimate notice a lost stay cable?

Two campaigns of ``--passes`` crossings each (there and back, KPH preset, 72 km/h): one on
the intact bridge, one with cable sets left out (``BridgeConfig.cable_stayed.lost_cables``;
default: set 27, the longest main-span stay, and, as a heavier case, sets 24-27). The two
campaigns have independent seeds (wind, road, traffic, noise: two different days). Each
campaign is identified by this project's estimator (``OnlineEstimator``, method welch with
the car removed, passes combined). A campaign's frequency of a mode is the peak of its
spectrum averaged over all passes, with the delete-one jackknife's standard error over the
passes (``sim_core.identify.confidence.jackknife_frequency``); ``detect_change`` compares
the two (Welch's t-test, 1 % level). The reference where each mode is searched (within
+-``--window`` of it) is the intact campaign's own estimate (no model knowledge): on the
lateral channel its lowest peak below 1 Hz (L1). The model's own frequencies before and
after are printed next to it: the estimate can only see what the channel carries.

The vertical channel (``--channel vertical``; both by default) does the same for the first two
vertical modes V1 and V2, which a lost stay moves most: ``EstimatorConfig.vertical``
(0.2-0.65 Hz, the car's bounce and pitch removed, the road cancelled by the two axles); the
references are the intact campaign's two peaks.

A third campaign on the intact bridge (another seed) is compared the same way: a
significant "change" there is a false alarm. ``--seeds N`` repeats everything with N
independent seeds and prints, per mode and campaign, how often the shift was significant.

The campaigns are the runs of ``campaigns/change_detection.toml`` (:mod:`sim_core.campaign`,
the same code as ``vbi campaign``, whose summary gives the same comparison), on Dask: a
``LocalCluster`` of ``--jobs`` workers or the cluster of ``--scheduler ADDRESS``; the options
below change its grid.

Run: ``python benchmarks/bench_change_detection.py [--passes 5] [--seed 1] [--seeds 1]
[--channel lateral vertical] [--window 0.2] [--jobs 2] [--scheduler ADDRESS]
[--out DIR [--resume]]`` (both channels by default, from the same campaigns).
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # before numpy: one core per worker

import argparse  # noqa: E402
import sys  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

from sim_core.campaign import Campaign, load  # noqa: E402
from sim_core.campaign.scoring import SPECS  # noqa: E402
from sim_core.campaign.summary import change_summary  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_estimator_channels import run_on_dask  # noqa: E402

CAMPAIGN = Path(__file__).resolve().parent.parent / "campaigns" / "change_detection.toml"


def campaign_for(args: argparse.Namespace) -> Campaign:
    """``campaigns/change_detection.toml`` with the options' seeds, passes, channels and
    search window."""
    return load(
        CAMPAIGN,
        grid={"seeds": {"first": args.seed, "count": args.seeds}, "passes": [args.passes]},
        score={"channels": list(args.channel), "methods": ["estimator"]},
        change={"window_fraction": args.window},
    )


def progress(done: int, total: int, failed: int) -> None:
    """One line per finished campaign on stderr."""
    extra = f", {failed} failed" if failed else ""
    print(f"  {done}/{total} campaigns{extra}", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> None:
    """Run the intact, control and damaged campaigns of each seed and print the comparison
    (one seed) or the detection rates (several)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--passes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1, help="the first seed")
    parser.add_argument("--seeds", type=int, default=1, help="independent repetitions")
    parser.add_argument(
        "--channel",
        nargs="+",
        choices=tuple(SPECS),
        default=list(SPECS),
        help="IMU channels (from the same campaigns)",
    )
    parser.add_argument(
        "--window", type=float, default=0.2, help="search +-this fraction around a reference"
    )
    parser.add_argument("--jobs", type=int, default=2, help="LocalCluster workers")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler")
    parser.add_argument(
        "--out", type=Path, help="campaign directory (default: a new temporary one)"
    )
    parser.add_argument("--resume", action="store_true", help="continue the campaign in --out")
    args = parser.parse_args([] if argv is None and __name__ != "__main__" else argv)
    if args.passes < 2:
        parser.error("--passes must be at least 2 (the jackknife leaves one out)")
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    campaign = campaign_for(args)
    done, _ = run_on_dask(campaign, args, "bench_change_detection_", progress)
    for row in done.rows.values():
        if row["status"] != "ok":
            print(f"  campaign failed: {row['key']}: {row['error']}")
    entries = change_summary(campaign, done.rows, done.spectra)
    seeds = range(args.seed, args.seed + args.seeds)
    for channel in args.channel:
        mine = [e for e in entries if e["channel"] == channel]
        truth = _model_modes(done.rows, channel)
        print(
            f"change detection, KPH 72 km/h, {args.passes} passes per campaign, {channel} "
            "channel; frequency of the all-pass average, jackknife standard error over passes"
        )
        if args.seeds == 1:
            print_one(mine, truth, args.window)
        else:
            print_rates(mine, seeds)


def _model_modes(rows: dict[str, dict[str, Any]], channel: str) -> dict[str, list[float]]:
    """Damage case -> the model's first two modes of the channel's kind, Hz."""
    out: dict[str, list[float]] = {}
    for row in rows.values():
        if row["status"] == "ok":
            out.setdefault(row["damage"], row["modes_hz"][channel])
    return out


def print_one(entries: list[dict[str, Any]], truth: dict[str, list[float]], window: float) -> None:
    """One seed: each campaign's estimate, shift and verdict."""
    for mode in dict.fromkeys(e["mode"] for e in entries):
        picked = [e for e in entries if e["mode"] == mode]
        rows = [r for e in picked for r in e["rows"]]
        index = int(mode[1:]) - 1
        before = rows[0]["before"]
        if before is None:
            print(f"  intact {mode}: {rows[0]['error']}")
            continue
        print(
            f"  intact {mode}: {before.frequency_hz:.4f} +- "
            f"{before.standard_error_hz:.4f} Hz (model {truth['intact'][index]:.4f})"
        )
        for entry, row in zip(picked, rows, strict=True):
            moved = f"the model's {mode} moved {entry['model_shift_percent']:+.2f} %"
            if row["change"] is None:
                print(
                    f"  {row['case']}: {mode} not found within {100 * window:g} % of "
                    f"{row['ref']:.4f} Hz ({row['error']}); {moved}"
                )
                continue
            after, change = row["after"], row["change"]
            print(
                f"  {row['case']}: {mode} {after.frequency_hz:.4f} +- "
                f"{after.standard_error_hz:.4f} Hz -> shift {change.shift_percent:+.2f} %, "
                f"t = {change.z_score:+.2f}, p = {change.p_value:.3g}: "
                f"{'SIGNIFICANT' if change.significant else 'not significant'} at 1 %; {moved}"
            )


def print_rates(entries: list[dict[str, Any]], seeds: range) -> None:
    """Several seeds: per mode and campaign, how often the shift was significant (for the
    control campaign, a false alarm) and the median estimated shift."""
    print(f"  {len(seeds)} seeds ({seeds.start}-{seeds.stop - 1}); significant at 1 %:")
    head = ("mode", "campaign", "model shift", "median est.", "significant", "not found")
    print("  {:5s} {:18s} {:>11s} {:>11s} {:>12s} {:>9s}".format(*head))
    for e in entries:
        median = e["median_shift_percent"]
        text = f"{median:+.2f} %" if median is not None else "-"
        print(
            f"  {e['mode']:<5s} {e['case']:18s} {e['model_shift_percent']:+10.2f} % "
            f"{text:>11s} {e['significant']:>7d} of {e['seeds']:<2d} {e['not_found']:>9d}"
        )


if __name__ == "__main__":
    main()
