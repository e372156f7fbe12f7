"""Change detection (issue #8): does the drive-by estimate notice a lost stay cable?

Two campaigns of ``--passes`` crossings each (there and back, KPH preset, 72 km/h): one on
the intact bridge, one with cable sets left out (``BridgeConfig.cable_stayed.lost_cables``;
default: set 27, the longest main-span stay, and, as a heavier case, sets 24-27). The two
campaigns have independent seeds (wind, road, traffic, noise: two different days). Each
crossing is identified on its own by this project's estimator (``OnlineEstimator``, method
welch with the car removed, ``combine_passes`` off, its three largest peaks), so that each
pass gives one independent estimate. The reference is the intact campaign's L1: the median
of its passes' lowest peaks below 1 Hz (no model knowledge). Each pass's peak nearest to it,
within 10 % (a pass without one did not see the mode and is left out), forms the two sets
that ``sim_core.identify.confidence.detect_change`` compares (Welch's t-test, 1 % level).
The model's own frequencies before and after are printed next to it: the estimate can only
see what the lateral channel carries.

Run: ``python benchmarks/bench_change_detection.py [--passes 5] [--seed 1] [--jobs 2]``.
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

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_estimator_quality import scenario_for  # noqa: E402

from sim_core.bridges import build_bridge  # noqa: E402
from sim_core.identify.confidence import FrequencyEstimate, detect_change  # noqa: E402
from sim_core.identify.errors import IdentifyError  # noqa: E402
from sim_core.identify.tracker import EstimatorConfig  # noqa: E402
from sim_core.scenario import Scenario  # noqa: E402
from sim_core.vbi.simulate import estimate_crossing, run_crossing  # noqa: E402

#: A pass's peak counts as its L1 estimate within this fraction of the reference.
MATCH_FRACTION = 0.1
DAMAGES: dict[str, tuple[int, ...]] = {"stay 27 lost": (27,), "stays 24-27 lost": (24, 25, 26, 27)}


def damaged(scenario: Scenario, lost: tuple[int, ...]) -> Scenario:
    """The scenario with the cable sets ``lost`` left out."""
    bridge = scenario.bridge
    return scenario.replace(
        bridge=bridge.replace(cable_stayed=bridge.cable_stayed.replace(lost_cables=lost))
    )


def campaign(args: tuple[int, tuple[int, ...], int]) -> list[list[float]]:
    """Per-pass lateral frequency estimates (each pass alone) of one campaign."""
    seed, lost, passes = args
    scenario = damaged(scenario_for(seed, 72.0, None, passes, 20.0), lost)
    result = run_crossing(scenario)
    config = EstimatorConfig(bridge_end_m=result.deck_length_m, combine_passes=False, peak_count=3)
    finals = [e for e in estimate_crossing(result, scenario, config) if e.final]
    return [[p.frequency_hz for p in e.peaks] for e in finals]


def reference_hz(per_pass: Sequence[Sequence[float]]) -> float:
    """The intact campaign's L1: the median over its passes of each pass's lowest
    estimate below 1 Hz (no model knowledge), Hz."""
    low = [min(f for f in found if f < 1.0) for found in per_pass if any(f < 1.0 for f in found)]
    if not low:
        raise RuntimeError("no pass of the intact campaign found a peak below 1 Hz")
    return float(np.median(low))


def lateral_modes(lost: tuple[int, ...]) -> list[float]:
    """The model's lateral frequencies (the first two), Hz."""
    scenario = damaged(scenario_for(1, 72.0, None, 1, 20.0), lost)
    modes = build_bridge(scenario.bridge).modes(scenario.solver.n_modes)
    kinds = np.array(modes.kinds)
    return [float(f) for f in np.asarray(modes.frequencies_hz)[kinds == "lateral"][:2]]


def nearest(per_pass: Sequence[Sequence[float]], reference_hz: float) -> list[float]:
    """Each pass's estimate nearest to the reference, NaN where none lies within
    ``MATCH_FRACTION`` of it (that pass did not see the mode; it is left out)."""
    out = []
    for found in per_pass:
        best = min(found, key=lambda f: abs(f - reference_hz)) if found else float("nan")
        close = abs(best - reference_hz) <= MATCH_FRACTION * reference_hz
        out.append(float(best) if close else float("nan"))
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """Run the intact and the damaged campaigns and print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--passes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args([] if argv is None and __name__ != "__main__" else argv)
    jobs = [(args.seed, (), args.passes)] + [
        (args.seed + 1000 * (k + 1), lost, args.passes) for k, lost in enumerate(DAMAGES.values())
    ]
    with ProcessPoolExecutor(max_workers=max(args.jobs, 1)) as pool:
        campaigns = list(pool.map(campaign, jobs))
    reference = reference_hz(campaigns[0])
    intact_modes = lateral_modes(())
    before = nearest(campaigns[0], reference)
    print(
        f"change detection, KPH 72 km/h, {args.passes} passes per campaign, lateral channel; "
        f"intact campaign's L1 (median of its passes) {reference:.4f} Hz (model "
        f"{intact_modes[0]:.4f})"
    )
    print(f"  intact per-pass L1: {', '.join(f'{f:.4f}' for f in before)} Hz (nan: not seen)")
    for (name, lost), per_pass in zip(DAMAGES.items(), campaigns[1:], strict=True):
        after = nearest(per_pass, reference)
        model = lateral_modes(lost)
        true_shift = 100.0 * (model[0] - intact_modes[0]) / intact_modes[0]
        try:
            change = detect_change(
                FrequencyEstimate.from_samples(before), FrequencyEstimate.from_samples(after)
            )
        except IdentifyError as exc:
            print(
                f"  {name}: per-pass L1 {', '.join(f'{f:.4f}' for f in after)} Hz -> no "
                f"comparison ({exc}: no pass saw the mode); the model's L1 moved "
                f"{true_shift:+.2f} %"
            )
            continue
        print(
            f"  {name}: per-pass L1 {', '.join(f'{f:.4f}' for f in after)} Hz -> shift "
            f"{change.shift_hz:+.4f} Hz ({change.shift_percent:+.2f} %), t = "
            f"{change.z_score:+.2f}, p = {change.p_value:.3g}: "
            f"{'SIGNIFICANT' if change.significant else 'not significant'} at 1 %; the "
            f"model's L1 moved {true_shift:+.2f} % ({model[0]:.4f} Hz)"
        )


if __name__ == "__main__":
    main()
