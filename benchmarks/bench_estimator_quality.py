"""Quality of the lateral-frequency estimators on simulated KPH crossings (``make bench``).

For each seed (and speed), one KPH crossing is simulated (``run_crossing``, wind, traffic,
IMU noise) and the first two lateral modes of the bridge model (L1, L2) are estimated by:

* ``a  summary``: today's single-window on-bridge spectrum, ``spectral_summary`` of
  ``sim_core.vbi.simulate`` (note: it reads ``acc_lateral_mps2``, the noise-free kinematic
  acceleration of the mount, without gravity's roll share: better than an IMU gives);
* ``a' imu 1win``: the same single Hann window on the IMU's lateral specific force;
* ``b  avg``: Welch averaging over windows of that crossing (``sim_core.identify.averaging``);
* ``c  avg+vr``: the same after vehicle removal (contact-point response,
  ``sim_core.identify.vehicle_removal``);
* ``d  N-pass avg`` / ``d  N-pass avg+vr``: the averaged spectra of N crossings pooled.
  The N passes are N *independent* crossings (different seeds: independent wind, road,
  traffic and noise); a true multi-pass scenario with one continuing wind field is not
  built yet. Rows are all (or up to ``--max-subsets`` random) N-subsets of the seeds, so
  they are not independent of each other;
* ``e  SSI-cov``: pyOMA2 covariance-driven SSI (single channel, relaxed hard criteria, see
  PEERS.md) on the on-bridge IMU channel (and after vehicle removal), decimated to 20 Hz;
  its two "peaks" are the two most populated clusters of stable poles in the band (no
  knowledge of the true frequencies). Skipped with a message when pyoma2 is missing.

Each method reports its two largest peaks in 0.3-2 Hz; the error of a mode is that of the
peak nearest to it, ``(f_peak - f_mode) / f_mode``. The table gives, per mode, the median
signed error, the spread (half the 16-84 percentile range) and ``hit``: the share of cases
with ``|error| < 3 %`` (a peak that is the mode, not a neighbour). ``conf`` is the share of
cases where that hit is also "confirmed" by ``sim_core.identify.confidence``.

Run: ``python benchmarks/bench_estimator_quality.py --seeds 10 --speeds-kmh 72 36 54 90``.
Takes a few to 25 s per crossing (slower at low speed).
"""

from __future__ import annotations

import argparse
import itertools
import logging
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from sim_core.identify.averaging import (
    AveragedSpectrum,
    AveragingConfig,
    average_psd,
    combine,
    on_bridge_segments,
)
from sim_core.identify.confidence import assess_peaks
from sim_core.identify.errors import IdentifyError
from sim_core.identify.spectrum import amplitude_spectrum, find_peaks_in_band
from sim_core.identify.vehicle_removal import recover_from_crossing
from sim_core.scenario import preset
from sim_core.vbi.simulate import run_crossing, spectral_summary

BAND_HZ = (0.3, 2.0)
HIT_FRACTION = 0.03
SSI_RATE_HZ = 20.0
SSI_BLOCK_ROWS = 80
SSI_MAX_ORDER = 60


@dataclass
class Case:
    """Peaks of one method on one case (a crossing or a pooled set of crossings)."""

    peaks_hz: list[float]
    confirmed: list[bool] = field(default_factory=list)


@dataclass
class Crossing:
    seed: int
    modes_hz: NDArray[np.float64]
    cases: dict[str, Case]
    averaged: dict[str, AveragedSpectrum]


def _ssi_available() -> bool:
    try:
        os.environ.setdefault("TQDM_DISABLE", "1")
        logging.getLogger("pyoma2").setLevel(logging.WARNING)
        import pyoma2  # noqa: F401
    except ImportError:
        return False
    logging.disable(logging.INFO)  # pyoma2 logs at INFO on import and on every run
    return True


def _ssi_peaks(signal: NDArray[np.float64], rate_hz: float) -> list[float]:
    """The two most populated clusters of stable SSI-cov poles in the band, Hz."""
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
        return []
    fn = np.asarray(result.Fn_poles, dtype=np.float64)
    stable = np.asarray(result.Lab) == 1
    f = np.sort(fn[stable & np.isfinite(fn) & (fn >= BAND_HZ[0]) & (fn <= BAND_HZ[1])])
    if f.size == 0:
        return []
    # clusters: runs of sorted frequencies with relative gaps below 1 %
    breaks = np.flatnonzero(np.diff(f) / f[:-1] > 0.01) + 1
    clusters = np.split(f, breaks)
    clusters.sort(key=lambda c: -c.size)
    return sorted(float(np.median(c)) for c in clusters[:2])


def _peaks_of(averaged: AveragedSpectrum) -> Case:
    try:
        peaks = averaged.peaks(BAND_HZ, count=2)
    except IdentifyError:
        return Case([])
    assessed = assess_peaks(averaged, peaks)
    return Case([p.frequency_hz for p in peaks], [a.confirmed for a in assessed])


def simulate(seed: int, speed_mps: float, cfg: AveragingConfig, with_ssi: bool) -> Crossing:
    """One crossing and every single-crossing method on it."""
    base = preset("kph")
    scenario = base.replace(seed=seed, test_car=base.test_car.replace(speed_mps=speed_mps))
    result = run_crossing(scenario)
    kinds = np.array(result.modal_kinds)
    modes = np.asarray(result.modal_frequencies_hz[kinds == "lateral"][:2], dtype=np.float64)
    rate = 1.0 / float(np.median(np.diff(result.t_s)))
    on = result.on_bridge
    raw = np.asarray(result.imu_specific_force_mps2[:, 1], dtype=np.float64)
    recovered = recover_from_crossing(result, scenario).acceleration_mps2
    cases: dict[str, Case] = {}
    summary = spectral_summary(result, lateral_band_hz=BAND_HZ, count=2)
    cases["a  summary"] = Case([row["frequency_hz"] for row in summary["lateral"]["peaks"]])
    single = amplitude_spectrum(raw[on], rate)
    cases["a' imu 1win"] = Case([p.frequency_hz for p in find_peaks_in_band(single, BAND_HZ)])
    averaged = {
        "raw": average_psd([on_bridge_segments(raw, on)], rate, cfg),
        "vr": average_psd([on_bridge_segments(recovered, on)], rate, cfg),
    }
    cases["b  avg"] = _peaks_of(averaged["raw"])
    cases["c  avg+vr"] = _peaks_of(averaged["vr"])
    if with_ssi:
        cases["e  SSI-cov"] = Case(_ssi_peaks(raw[on], rate))
        cases["e  SSI-cov+vr"] = Case(_ssi_peaks(recovered[on], rate))
    return Crossing(seed, modes, cases, averaged)


def _error_row(
    cases: Sequence[Case], modes_hz: NDArray[np.float64], j: int
) -> tuple[float, float, float, float]:
    """Median signed error, spread (half 16-84 %), hit and confirmed shares for mode j."""
    errors, confirmed = [], []
    for case in cases:
        if not case.peaks_hz:
            errors.append(np.inf)
            confirmed.append(False)
            continue
        peaks = np.asarray(case.peaks_hz)
        k = int(np.argmin(np.abs(peaks - modes_hz[j])))
        errors.append((peaks[k] - modes_hz[j]) / modes_hz[j])
        confirmed.append(bool(case.confirmed[k]) if case.confirmed else False)
    e = np.asarray(errors)
    finite = e[np.isfinite(e)]
    median = float(np.median(finite)) if finite.size else float("nan")
    spread = (
        0.5 * float(np.percentile(finite, 84) - np.percentile(finite, 16))
        if finite.size
        else float("nan")
    )
    hits = np.abs(e) < HIT_FRACTION
    return median, spread, float(np.mean(hits)), float(np.mean(hits & np.asarray(confirmed)))


def pooled_cases(
    crossings: Sequence[Crossing], n_passes: int, key: str, max_subsets: int
) -> list[Case]:
    """Peaks of the pooled averaged spectra of N-subsets of the crossings."""
    subsets = list(itertools.combinations(range(len(crossings)), n_passes))
    if len(subsets) > max_subsets:
        rng = np.random.default_rng(0)
        chosen = rng.choice(len(subsets), size=max_subsets, replace=False)
        subsets = [subsets[i] for i in sorted(chosen)]
    return [_peaks_of(combine(*(crossings[i].averaged[key] for i in s))) for s in subsets]


def report(
    crossings: Sequence[Crossing],
    speed_kmh: float,
    n_passes: int,
    max_subsets: int,
    cfg: AveragingConfig,
) -> None:
    """Print the table of one speed."""
    modes = crossings[0].modes_hz
    names = list(crossings[0].cases)
    rows: list[tuple[str, list[Case]]] = [(n, [c.cases[n] for c in crossings]) for n in names]
    if 1 < n_passes <= len(crossings):
        for key, label in (("raw", "avg"), ("vr", "avg+vr")):
            rows.append(
                (
                    f"d  {n_passes}-pass {label}",
                    pooled_cases(crossings, n_passes, key, max_subsets),
                )
            )
        rows.sort(key=lambda r: r[0][:2])
    n_win = [c.averaged["raw"].n_windows for c in crossings]
    print(
        f"\nKPH, {speed_kmh:g} km/h, {len(crossings)} seeds "
        f"({', '.join(str(c.seed) for c in crossings)}); averaging: {cfg.window_s:g} s windows, "
        f"{100 * cfg.overlap_fraction:g} % overlap, {min(n_win)}-{max(n_win)} windows per "
        f"crossing; modes L1 = {modes[0]:.4f} Hz, L2 = {modes[1]:.4f} Hz"
    )
    head = f"{'method':22s} {'cases':>5s} |"
    for j in range(len(modes)):
        head += f" L{j + 1} median  spread   hit  conf |"
    print(head)
    print("-" * len(head))
    for name, cases in rows:
        line = f"{name:22s} {len(cases):5d} |"
        for j in range(len(modes)):
            median, spread, hit, conf = _error_row(cases, modes, j)
            conf_text = f"{100 * conf:4.0f}%" if cases and cases[0].confirmed else "    -"
            line += f" {100 * median:+8.2f}% {100 * spread:6.2f}% {100 * hit:4.0f}% {conf_text} |"
        print(line)


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the options, run the crossings and print one table per speed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--seeds", type=int, default=10, help="crossings per speed")
    parser.add_argument("--first-seed", type=int, default=1)
    parser.add_argument("--speeds-kmh", type=float, nargs="+", default=[72.0])
    parser.add_argument("--passes", type=int, default=3, help="N of the N-pass rows")
    parser.add_argument("--max-subsets", type=int, default=60)
    parser.add_argument("--window-s", type=float, default=AveragingConfig().window_s)
    args = parser.parse_args([] if argv is None and __name__ != "__main__" else argv)
    cfg = AveragingConfig(
        window_s=args.window_s, band_low_hz=BAND_HZ[0], band_high_hz=BAND_HZ[1], peak_count=2
    )
    with_ssi = _ssi_available()
    if not with_ssi:
        print(
            "pyoma2 is not installed: the SSI-cov reference rows are skipped "
            "(pip install pyoma-2==1.4.3)"
        )
    for speed_kmh in args.speeds_kmh:
        crossings = []
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            start = time.perf_counter()
            crossings.append(simulate(seed, speed_kmh / 3.6, cfg, with_ssi))
            print(
                f"  {speed_kmh:g} km/h seed {seed}: {time.perf_counter() - start:.1f} s",
                file=sys.stderr,
                flush=True,
            )
        report(crossings, speed_kmh, args.passes, args.max_subsets, cfg)


if __name__ == "__main__":
    main()
