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

Run: ``python benchmarks/bench_change_detection.py [--passes 5] [--seed 1]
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
    the lateral channel, the two peaks (V1, V2) on the vertical one."""
    if channel == "lateral":
        low = [f for f in peaks_hz if f < 1.0]
        if not low:
            raise RuntimeError("the intact campaign has no peak below 1 Hz")
        return [min(low)]
    if len(peaks_hz) < 2:
        raise RuntimeError(f"the intact campaign has {len(peaks_hz)} vertical peaks, not two")
    return sorted(peaks_hz)[:2]


def model_modes(lost: tuple[int, ...], kind: str) -> list[float]:
    """The model's first two modes of ``kind`` (lateral, vertical), Hz."""
    scenario = damaged(scenario_for(1, 72.0, None, 1, 20.0), lost)
    modes = build_bridge(scenario.bridge).modes(scenario.solver.n_modes)
    kinds = np.array(modes.kinds)
    return [float(f) for f in np.asarray(modes.frequencies_hz)[kinds == kind][:2]]


def main(argv: Sequence[str] | None = None) -> None:
    """Run the intact and the damaged campaigns and print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--passes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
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
    channels = tuple(args.channel)
    jobs = [(args.seed, (), args.passes, channels)] + [
        (args.seed + 1000 * (k + 1), lost, args.passes, channels)
        for k, lost in enumerate(DAMAGES.values())
    ]
    with ProcessPoolExecutor(max_workers=max(args.jobs, 1)) as pool:
        campaigns = list(pool.map(campaign, jobs))
    for channel in channels:
        report(channel, [c[channel] for c in campaigns], args.passes, args.window)


def report(
    channel: str, campaigns: list[tuple[list[float], list[Any]]], passes: int, window: float
) -> None:
    """Print one channel's comparison: the intact campaign against each damaged one."""
    spec = SPECS[channel]
    intact_modes = model_modes((), spec.kind)
    damaged_modes = {name: model_modes(lost, spec.kind) for name, lost in DAMAGES.items()}
    references = references_hz(campaigns[0][0], channel)
    print(
        f"change detection, KPH 72 km/h, {passes} passes per campaign, {channel} "
        "channel; frequency of the all-pass average, jackknife standard error over passes"
    )
    for mode, reference in enumerate(references):
        label = f"{spec.label}{mode + 1}"
        before = jackknife_frequency(campaigns[0][1], reference, window_fraction=window)
        print(
            f"  intact {label}: {before.frequency_hz:.4f} +- {before.standard_error_hz:.4f} Hz "
            f"(model {intact_modes[mode]:.4f})"
        )
        for name, (_, spectra) in zip(DAMAGES, campaigns[1:], strict=True):
            model = damaged_modes[name]
            true_shift = 100.0 * (model[mode] - intact_modes[mode]) / intact_modes[mode]
            try:
                after = jackknife_frequency(spectra, reference, window_fraction=window)
            except IdentifyError as exc:
                print(
                    f"  {name}: {label} not found within {100 * window:g} % of "
                    f"{reference:.4f} Hz ({exc}); the model's {label} moved {true_shift:+.2f} %"
                )
                continue
            change = detect_change(before, after)
            print(
                f"  {name}: {label} {after.frequency_hz:.4f} +- {after.standard_error_hz:.4f} "
                f"Hz -> shift {change.shift_percent:+.2f} %, t = {change.z_score:+.2f}, p = "
                f"{change.p_value:.3g}: "
                f"{'SIGNIFICANT' if change.significant else 'not significant'} at 1 %; the "
                f"model's {label} moved {true_shift:+.2f} % ({model[mode]:.4f} Hz)"
            )


if __name__ == "__main__":
    main()
