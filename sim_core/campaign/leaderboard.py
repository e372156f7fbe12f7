"""The methods side by side: each method's errors, detections and false confirmations over a
campaign's runs, against the number of passes (what ``report.html`` and
``benchmarks/bench_estimator_quality.py`` tabulate).

:func:`pass_statistics` reads the rows' ``by_passes`` (a campaign with ``score.pass_counts``:
every method's confirmed and tentative peaks after N passes, per car model) and gives, per
(car model, method, N), each run's error of the first two modes (:func:`~sim_core.campaign.
metrics.mode_error`, any peak), whether a confirmed peak detected each, and whether the
final estimate held a false confirmation (:mod:`sim_core.campaign.metrics`).

A campaign without ``pass_counts`` keeps each method's peaks after the first and the last
pass without their status (``estimates_hz``): :func:`first_last_statistics` then gives the
errors after 1 and after all passes, the detection as the summary counts it (the nearest
peak within ``hit_fraction``, :func:`sim_core.campaign.summary.summary`) and no false
confirmations (None): a row without a peak's status cannot tell.

Only the runs that finished (``status == "ok"``) are counted; the failed and lost ones are
the report's to list.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim_core.campaign.metrics import detected, false_confirmations, mode_error
from sim_core.campaign.scoring import WHEN

Row = Mapping[str, Any]
#: (car model, method, passes N)
StatKey = tuple[str, str, int]


@dataclass(frozen=True)
class PassStats:
    """One method after N passes over a campaign's finished runs.

    Attributes:
        errors: (runs, modes) relative errors of the nearest peak (inf: no peak).
        hits: (runs, modes) detected (a confirmed peak within ``hit_fraction``).
        false: (runs,) the estimate held a confirmed peak matching no mode of the kind;
            None when the rows do not say which peaks were confirmed.
    """

    errors: NDArray[np.float64]
    hits: NDArray[np.bool_]
    false: NDArray[np.bool_] | None


def finished(rows: Sequence[Row]) -> list[Row]:
    """The rows of the runs that finished."""
    return [r for r in rows if r.get("status") == "ok"]


def peaks_of(
    row: Row, channel: str, model: str, method: str, n: int
) -> tuple[list[float], list[float]]:
    """(confirmed, tentative) peak frequencies of one run after ``n`` passes, Hz."""
    cell = row["by_passes"][channel][model][method][str(n)]
    return list(cell["confirmed_hz"]), list(cell["tentative_hz"])


def pass_statistics(
    rows: Sequence[Row],
    channel: str,
    hit_fraction: float,
    kind_modes_hz: Callable[[Row], Sequence[float]],
) -> dict[StatKey, PassStats]:
    """(car model, method, N) -> :class:`PassStats` from the finished rows' ``by_passes``.

    Args:
        kind_modes_hz: a run's modes of the channel's kind (the truth of a false
            confirmation; the first two of them, the row's ``modes_hz``, are scored).
    """
    ok = [r for r in finished(rows) if channel in r.get("by_passes", {})]
    out: dict[StatKey, PassStats] = {}
    if not ok:
        return out
    sample = ok[0]["by_passes"][channel]
    truth = [kind_modes_hz(row) for row in ok]
    # every method and car model the rows hold, in the rows' order (a method scored here
    # need not be a built-in one)
    for model in sample:
        for method in sample[model]:
            for key in sample[model][method]:
                n = int(key)
                modes = len(ok[0]["modes_hz"][channel][:2])
                errors = np.zeros((len(ok), modes))
                hits = np.zeros((len(ok), modes), dtype=bool)
                false = np.zeros(len(ok), dtype=bool)
                for i, row in enumerate(ok):
                    confirmed, tentative = peaks_of(row, channel, model, method, n)
                    for j, mode in enumerate(row["modes_hz"][channel][:modes]):
                        errors[i, j] = mode_error(confirmed + tentative, mode)
                        hits[i, j] = detected(confirmed, mode, hit_fraction)
                    false[i] = bool(false_confirmations(confirmed, truth[i], hit_fraction))
                out[(model, method, n)] = PassStats(errors, hits, false)
    return out


def first_last_statistics(
    rows: Sequence[Row], channel: str, methods: Sequence[str], hit_fraction: float
) -> dict[StatKey, PassStats]:
    """("exact", method, N) -> :class:`PassStats` after the first (N = 1) and the last pass
    (N = the runs' passes, those of one grid cell) from the rows' ``errors``; ``false`` is
    None."""
    ok = [r for r in finished(rows) if channel in r.get("errors", {})]
    out: dict[StatKey, PassStats] = {}
    if not ok:
        return out
    last = max(int(r["n_passes"]) for r in ok)
    for method in methods:
        for when, n in zip(WHEN, (1, last), strict=True):
            if when == "last" and n == 1:
                continue  # one pass: the last is the first
            errors = np.array(
                [
                    [
                        np.inf if e is None else float(e)
                        for e in r["errors"][channel].get(method, {}).get(when, [None, None])
                    ]
                    for r in ok
                ],
                dtype=np.float64,
            )
            out[("exact", method, n)] = PassStats(errors, errors < hit_fraction, None)
    return out


def statistics(
    rows: Sequence[Row],
    channel: str,
    methods: Sequence[str],
    hit_fraction: float,
    kind_modes_hz: Callable[[Row], Sequence[float]],
) -> dict[StatKey, PassStats]:
    """:func:`pass_statistics` when the rows have ``by_passes``, else
    :func:`first_last_statistics`."""
    if any("by_passes" in r for r in finished(rows)):
        return pass_statistics(rows, channel, hit_fraction, kind_modes_hz)
    return first_last_statistics(rows, channel, methods, hit_fraction)
