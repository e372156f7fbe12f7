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

Run: ``python benchmarks/bench_change_detection.py [--passes 5] [--seed 1] [--seeds 1]
[--channel lateral vertical] [--window 0.2] [--jobs 2]`` (both channels by default, from the
same campaigns).
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # before numpy: one core per job

import argparse  # noqa: E402
import sys  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_estimator_quality import SPECS, channel_config, scenario_for  # noqa: E402

from sim_core.bridges import build_bridge  # noqa: E402
from sim_core.identify.confidence import detect_change, jackknife_frequency  # noqa: E402
from sim_core.identify.errors import IdentifyError  # noqa: E402
from sim_core.identify.tracker import OnlineEstimator  # noqa: E402
from sim_core.scenario import Scenario  # noqa: E402
from sim_core.vbi.simulate import feed_crossing, run_crossing  # noqa: E402

DAMAGES: dict[str, tuple[int, ...]] = {"stay 27 lost": (27,), "stays 24-27 lost": (24, 25, 26, 27)}


def damaged(scenario: Scenario, lost: tuple[int, ...]) -> Scenario:
    """The scenario with the cable sets ``lost`` left out."""
    bridge = scenario.bridge
    return scenario.replace(
        bridge=bridge.replace(cable_stayed=bridge.cable_stayed.replace(lost_cables=lost))
    )


def campaign(
    args: tuple[int, tuple[int, ...], int, tuple[str, ...]],
) -> dict[str, tuple[list[float], list[Any]]]:
    """One campaign, per channel: the peaks of its all-pass average and each pass's own
    averaged spectrum."""
    seed, lost, passes, channels = args
    scenario = damaged(scenario_for(seed, 72.0, None, passes, 20.0), lost)
    result = run_crossing(scenario)
    out = {}
    for channel in channels:
        config = channel_config(channel, result.deck_length_m)
        if channel == "lateral":
            config = config.replace(peak_count=3)
        estimator = OnlineEstimator.for_scenario(config, scenario)
        finals = [e for e in feed_crossing(estimator, result) if e.final]
        out[channel] = ([p.frequency_hz for p in finals[-1].peaks], list(estimator.pass_spectra))
    return out


def references_hz(peaks_hz: Sequence[float], channel: str) -> list[float]:
    """The intact campaign's modes from its all-pass peaks: the lowest below 1 Hz (L1) on
    the lateral channel, the two peaks (V1, V2) on the vertical one; fewer if it has fewer
    (a seed without them then has no rows for them)."""
    if channel == "lateral":
        low = [f for f in peaks_hz if f < 1.0]
        return [min(low)] if low else []
    return sorted(peaks_hz)[:2]


def model_modes(lost: tuple[int, ...], kind: str) -> list[float]:
    """The model's first two modes of ``kind`` (lateral, vertical), Hz."""
    scenario = damaged(scenario_for(1, 72.0, None, 1, 20.0), lost)
    modes = build_bridge(scenario.bridge).modes(scenario.solver.n_modes)
    kinds = np.array(modes.kinds)
    return [float(f) for f in np.asarray(modes.frequencies_hz)[kinds == kind][:2]]


#: A second intact campaign on another day: a significant "change" against it is a false alarm.
CONTROL = "intact again"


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
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args([] if argv is None and __name__ != "__main__" else argv)
    if args.passes < 2:
        parser.error("--passes must be at least 2 (the jackknife leaves one out)")
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    channels = tuple(args.channel)
    cases: list[tuple[str, tuple[int, ...], int]] = [("intact", (), 0), (CONTROL, (), 5000)]
    cases += [(name, lost, 1000 * (k + 1)) for k, (name, lost) in enumerate(DAMAGES.items())]
    seeds = range(args.seed, args.seed + args.seeds)
    jobs = [
        (seed + offset, lost, args.passes, channels) for seed in seeds for _, lost, offset in cases
    ]
    with ProcessPoolExecutor(max_workers=max(args.jobs, 1)) as pool:
        done = list(pool.map(campaign, jobs))
    names = [name for name, _, _ in cases]
    per_seed = [
        dict(zip(names, done[k : k + len(names)], strict=True))
        for k in range(0, len(done), len(names))
    ]
    for channel in channels:
        spec = SPECS[channel]
        truth = {name: model_modes(lost, spec.kind) for name, lost, _ in cases}
        rows = [
            compare(channel, {n: c[channel] for n, c in runs.items()}, args.window)
            for runs in per_seed
        ]
        print(
            f"change detection, KPH 72 km/h, {args.passes} passes per campaign, {channel} "
            "channel; frequency of the all-pass average, jackknife standard error over passes"
        )
        if args.seeds == 1:
            print_one(rows[0], truth, spec.label, args.window)
        else:
            print_rates(rows, truth, spec.label, seeds)


def compare(
    channel: str, runs: dict[str, tuple[list[float], list[Any]]], window: float
) -> list[dict[str, Any]]:
    """Each mode of the intact campaign against every other campaign of one seed."""
    out = []
    for mode, reference in enumerate(references_hz(runs["intact"][0], channel)):
        missing = ""
        try:
            before = jackknife_frequency(runs["intact"][1], reference, window_fraction=window)
        except IdentifyError as exc:  # a leave-one-out average of the intact passes lost it
            before, missing = None, f"intact campaign: {exc}"
        for name, (_, spectra) in runs.items():
            if name == "intact":
                continue
            row: dict[str, Any] = {"mode": mode, "case": name, "before": before, "ref": reference}
            if before is None:
                row["error"] = missing
                out.append(row)
                continue
            try:
                after = jackknife_frequency(spectra, reference, window_fraction=window)
            except IdentifyError as exc:
                row["error"] = str(exc)
            else:
                row["after"] = after
                row["change"] = detect_change(before, after)
            out.append(row)
    return out


def _model_shift(truth: dict[str, list[float]], case: str, mode: int) -> float:
    return 100.0 * (truth[case][mode] - truth["intact"][mode]) / truth["intact"][mode]


def print_one(
    rows: list[dict[str, Any]], truth: dict[str, list[float]], label: str, window: float
) -> None:
    """One seed: each campaign's estimate, shift and verdict."""
    for mode in sorted({r["mode"] for r in rows}):
        first = next(r for r in rows if r["mode"] == mode)
        before = first["before"]
        if before is None:
            print(f"  intact {label}{mode + 1}: {first['error']}")
            continue
        print(
            f"  intact {label}{mode + 1}: {before.frequency_hz:.4f} +- "
            f"{before.standard_error_hz:.4f} Hz (model {truth['intact'][mode]:.4f})"
        )
        for row in (r for r in rows if r["mode"] == mode):
            name = row["case"]
            moved = f"the model's {label}{mode + 1} moved {_model_shift(truth, name, mode):+.2f} %"
            if "error" in row:
                print(
                    f"  {name}: {label}{mode + 1} not found within {100 * window:g} % of "
                    f"{row['ref']:.4f} Hz ({row['error']}); {moved}"
                )
                continue
            after, change = row["after"], row["change"]
            print(
                f"  {name}: {label}{mode + 1} {after.frequency_hz:.4f} +- "
                f"{after.standard_error_hz:.4f} Hz -> shift {change.shift_percent:+.2f} %, "
                f"t = {change.z_score:+.2f}, p = {change.p_value:.3g}: "
                f"{'SIGNIFICANT' if change.significant else 'not significant'} at 1 %; {moved}"
            )


def print_rates(
    rows: list[list[dict[str, Any]]],
    truth: dict[str, list[float]],
    label: str,
    seeds: range,
) -> None:
    """Several seeds: per mode and campaign, how often the shift was significant (for the
    control campaign, a false alarm) and the median estimated shift."""
    print(f"  {len(seeds)} seeds ({seeds.start}-{seeds.stop - 1}); significant at 1 %:")
    head = ("mode", "campaign", "model shift", "median est.", "significant", "not found")
    print("  {:5s} {:18s} {:>11s} {:>11s} {:>12s} {:>9s}".format(*head))
    flat = [r for seed_rows in rows for r in seed_rows]
    for mode in sorted({r["mode"] for r in flat}):
        for case in dict.fromkeys(r["case"] for r in flat):
            picked = [r for r in flat if r["mode"] == mode and r["case"] == case]
            found = [r for r in picked if "change" in r]
            shifts = [r["change"].shift_percent for r in found]
            hits = sum(r["change"].significant for r in found)
            median = f"{np.median(shifts):+.2f} %" if shifts else "-"
            print(
                f"  {label}{mode + 1:<4d} {case:18s} {_model_shift(truth, case, mode):+10.2f} % "
                f"{median:>11s} {hits:>7d} of {len(picked):<2d} {len(picked) - len(found):>9d}"
            )


if __name__ == "__main__":
    main()
