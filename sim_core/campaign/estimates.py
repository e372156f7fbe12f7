"""Scoring a recorded stream of estimates against the model's modes (``vbi score``), with
the campaign's metrics (:mod:`sim_core.campaign.metrics`), for an estimator in any language.

An estimator publishes estimates as it goes (``vbi_interfaces/msg/FrequencyEstimate``); the
one that closes a crossing is *final*, and the N-th final estimate is the estimator's answer
"after N passes" (the campaign's ``by_passes``: :func:`sim_core.campaign.scoring.
score_pass_counts` reads the N-th final estimate too). Truth: the recording's modes
(``/bridge/modes``); the scored modes are the first two of the channel's kind, as the
campaign scores them (:func:`sim_core.campaign.scoring.channel_modes`).

Per stream (:func:`score_stream`), after each number of passes N: each scored mode's error
of the nearest peak (any status: the campaign's ``errors`` after the first and the last pass
are N = 1 and N = the last), the error of the nearest *confirmed* peak, whether a confirmed
peak detected it, and the confirmed peaks matching no mode of the kind (false
confirmations). Per mode, the time to the first confirmation: the stamp (s of the
recording's clock, the end of the estimate's window) of the first estimate, final or not,
holding a confirmed peak within ``hit_fraction`` of the mode, and the pass it came in (the
finals before it plus one).

Over several streams (:func:`aggregate`): per N and mode, the median and 10-90 % band of the
errors (a stream with fewer than N finals counts as no peak), the detection rate, the share
of streams whose N-th final held a false confirmation; per mode the median and band of the
times to the first confirmation, over the streams that confirmed it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim_core.campaign.metrics import band, detected, false_confirmations, mode_error
from sim_core.campaign.scoring import SPECS
from sim_core.errors import SimCoreError

NS_PER_S = 1_000_000_000


class ScoreError(SimCoreError):
    """A stream cannot be scored (no modes of the channel's kind); the message says why."""


@dataclass(frozen=True)
class RecordedEstimate:
    """One estimate as recorded.

    Attributes:
        stamp_ns: the end of its analysis window, ns of the recording's clock.
        final: it closes a crossing.
        confirmed_hz, tentative_hz: its peaks by status, Hz.
    """

    stamp_ns: int
    final: bool
    confirmed_hz: tuple[float, ...]
    tentative_hz: tuple[float, ...]


def scored_modes(
    frequencies_hz: Sequence[float], kinds: Sequence[str], channel: str
) -> tuple[list[str], list[float], list[float]]:
    """(labels, the scored modes' frequencies, every mode of the channel's kind), Hz: the
    first two of the kind in the model's order (``L1``, ``L2`` or ``V1``, ``V2``).

    Raises:
        ScoreError: the model has no mode of the channel's kind.
    """
    spec = SPECS[channel]
    of_kind = [float(f) for f, k in zip(frequencies_hz, kinds, strict=True) if k == spec.kind]
    if not of_kind:
        held = ", ".join(sorted(set(kinds))) or "none"
        raise ScoreError(f"the modes hold no {spec.kind} mode (kinds: {held})")
    scored = of_kind[:2]
    return [f"{spec.label}{j + 1}" for j in range(len(scored))], scored, of_kind


def score_stream(
    estimates: Sequence[RecordedEstimate],
    frequencies_hz: Sequence[float],
    kinds: Sequence[str],
    channel: str,
    hit_fraction: float,
) -> dict[str, Any]:
    """One stream's scores (JSON-ready; None for an error of no peak).

    Returns:
        ``{"channel", "labels", "modes_hz", "estimates", "finals", "by_passes": [{"passes",
        "confirmed_hz", "tentative_hz", "errors", "confirmed_errors", "detected",
        "false_confirmations_hz"}, ...], "first_confirmation": [{"t_s", "pass"} | None per
        mode]}``.

    Raises:
        ScoreError: the modes hold no mode of the channel's kind.
    """
    labels, modes, kind_modes = scored_modes(frequencies_hz, kinds, channel)
    ordered = sorted(estimates, key=lambda e: e.stamp_ns)
    finals = [e for e in estimates if e.final]  # in the order the estimator gave them
    by_passes = []
    for n, estimate in enumerate(finals, start=1):
        peaks = list(estimate.confirmed_hz) + list(estimate.tentative_hz)
        by_passes.append(
            {
                "passes": n,
                "confirmed_hz": list(estimate.confirmed_hz),
                "tentative_hz": list(estimate.tentative_hz),
                "errors": [_none(mode_error(peaks, m)) for m in modes],
                "confirmed_errors": [_none(mode_error(estimate.confirmed_hz, m)) for m in modes],
                "detected": [detected(estimate.confirmed_hz, m, hit_fraction) for m in modes],
                "false_confirmations_hz": false_confirmations(
                    estimate.confirmed_hz, kind_modes, hit_fraction
                ),
            }
        )
    first: list[dict[str, Any] | None] = []
    for mode in modes:
        seen = None
        passes_done = 0
        for estimate in ordered:
            if detected(estimate.confirmed_hz, mode, hit_fraction):
                seen = {"t_s": estimate.stamp_ns / NS_PER_S, "pass": passes_done + 1}
                break
            passes_done += int(estimate.final)
        first.append(seen)
    return {
        "channel": channel,
        "labels": labels,
        "modes_hz": modes,
        "estimates": len(estimates),
        "finals": len(finals),
        "by_passes": by_passes,
        "first_confirmation": first,
    }


def aggregate(scores: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Over streams of one channel (:func:`score_stream`'s results): ``{"streams", "labels",
    "by_passes": [{"passes", "median", "p10", "p90", "detected", "false"}, ...],
    "first_confirmation": [{"median_s", "p10_s", "p90_s", "confirmed"}, ...]}``; per N and
    mode ``median``, ``p10``, ``p90`` are relative errors (None: no peak), ``detected`` and
    ``false`` shares of the streams."""
    labels: list[str] = max((s["labels"] for s in scores), key=len, default=[])
    most = max((s["finals"] for s in scores), default=0)
    rows = []
    for n in range(1, most + 1):
        errors = np.full((len(scores), len(labels)), np.inf)
        hits = np.zeros((len(scores), len(labels)), dtype=bool)
        false = np.zeros(len(scores), dtype=bool)
        for i, score in enumerate(scores):
            if score["finals"] < n:
                continue
            entry = score["by_passes"][n - 1]
            for j, e in enumerate(entry["errors"]):
                errors[i, j] = np.inf if e is None else e
                hits[i, j] = entry["detected"][j]
            false[i] = bool(entry["false_confirmations_hz"])
        spread = [band(errors[:, j]) for j in range(len(labels))]
        rows.append(
            {
                "passes": n,
                "median": [_none(s[0]) for s in spread],
                "p10": [_none(s[1]) for s in spread],
                "p90": [_none(s[2]) for s in spread],
                "detected": [float(np.mean(hits[:, j])) for j in range(len(labels))],
                "false": float(np.mean(false)),
            }
        )
    times = []
    for j in range(len(labels)):
        seen = [
            s["first_confirmation"][j]["t_s"]
            for s in scores
            if j < len(s["first_confirmation"]) and s["first_confirmation"][j] is not None
        ]
        median, p10, p90 = band(seen) if seen else (None, None, None)
        times.append({"median_s": median, "p10_s": p10, "p90_s": p90, "confirmed": len(seen)})
    return {
        "streams": len(scores),
        "labels": labels,
        "by_passes": rows,
        "first_confirmation": times,
    }


def _none(value: float) -> float | None:
    return value if np.isfinite(value) else None
