"""JSON forms of estimates and modal ground truth, and what an estimate may claim against it:
one definition for the estimator node's result file, ``vbi identify`` and ``vbi launch``
(times in s of the graph's clock)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from vbi_interfaces.msg import ModalFrequencies

    from sim_core.identify.plugin import PluginEstimate
    from sim_core.identify.tracker import Estimate


def estimate_dict(estimate: Estimate | PluginEstimate) -> dict[str, Any]:
    """An estimate (the engine's or a plug-in's) as JSON-ready data; a measure a plug-in
    did not give is null."""
    # Imported here: conversions loads the message packages, and ``vbi --help`` imports
    # this module (through ``vbi launch``).
    from vbi_ros.conversions import NS_PER_S

    return {
        "pass_index": estimate.pass_index,
        "final": estimate.final,
        "window_start_s": (
            estimate.window_end_ns
            if estimate.window_start_ns is None
            else estimate.window_start_ns
        )
        / NS_PER_S,
        "window_end_s": estimate.window_end_ns / NS_PER_S,
        "window_length_s": estimate.window_length_s,
        "sample_rate_hz": estimate.sample_rate_hz,
        "windows_combined": estimate.windows_combined,
        "passes_combined": estimate.passes_combined,
        "peaks": [
            {
                "frequency_hz": p.frequency_hz,
                "amplitude": p.amplitude,
                "prominence": p.prominence,
                "snr_db": p.snr_db,
                "confidence": p.confidence,
                "confirmed": p.confirmed,
            }
            for p in estimate.peaks
        ],
    }


def modes_dicts(msg: ModalFrequencies) -> list[dict[str, Any]]:
    """The modes of a ``/bridge/modes`` message as JSON-ready data."""
    from vbi_ros.conversions import KIND_NAMES

    return [
        {
            "index": int(m.index),
            "frequency_hz": float(m.frequency_hz),
            "kind": KIND_NAMES.get(int(m.kind), "other"),
            "damping_ratio": float(m.damping_ratio),
        }
        for m in msg.modes
    ]


#: A confirmed peak is an identified mode when a mode of the channel's kind lies within this
#: fraction of it (the detection criterion of the estimator benchmark, issue #17).
MATCH_FRACTION = 0.05
_KIND_LETTER = {"lateral": "L", "vertical": "V", "torsional": "T"}


def mode_labels(modes: list[dict[str, Any]]) -> dict[int, str]:
    """Mode index -> label by kind and order: L1, L2 (lateral), V1, T1, ...; other kinds by
    their name and order (``pylon 1``)."""
    counts: dict[str, int] = {}
    labels: dict[int, str] = {}
    for mode in sorted(modes, key=lambda m: m["frequency_hz"]):
        kind = mode["kind"]
        counts[kind] = counts.get(kind, 0) + 1
        letter = _KIND_LETTER.get(kind)
        labels[mode["index"]] = f"{letter}{counts[kind]}" if letter else f"{kind} {counts[kind]}"
    return labels


def classify_against_modes(
    peaks: Sequence[dict[str, Any]],
    modes: list[dict[str, Any]],
    channel: str,
    match_fraction: float = MATCH_FRACTION,
) -> dict[str, list[dict[str, Any]]]:
    """Split an estimate's peaks (``estimate_dict`` peaks) into what it may claim.

    * ``identified``: confirmed peaks with a mode of the channel's kind (any kind if the
      model has none of it) within ``match_fraction``: the mode, its label and the error;
    * ``unmatched``: confirmed peaks with no such mode (a confirmed false peak, or a mode
      the model lacks): the nearest mode only, no error;
    * ``tentative``: peaks not confirmed, with their SNR and no mode or error (a tentative
      peak is not an identification).

    With no ``modes`` (no ``/bridge/modes`` heard), confirmed peaks are all ``unmatched``.
    """
    same_kind = [m for m in modes if m["kind"] == channel] or list(modes)
    labels = mode_labels(modes)
    out: dict[str, list[dict[str, Any]]] = {"identified": [], "unmatched": [], "tentative": []}
    for peak in sorted(peaks, key=lambda p: p["frequency_hz"]):
        f = float(peak["frequency_hz"])
        if not peak.get("confirmed", False):
            out["tentative"].append({"peak_hz": f, "snr_db": peak.get("snr_db")})
            continue
        mode = min(same_kind, key=lambda m: abs(m["frequency_hz"] - f)) if same_kind else None
        if mode is None:
            out["unmatched"].append({"peak_hz": f, "nearest_mode_hz": None})
            continue
        error = f - mode["frequency_hz"]
        if mode["frequency_hz"] and abs(error) <= match_fraction * mode["frequency_hz"]:
            out["identified"].append(
                {
                    "peak_hz": f,
                    "mode_index": mode["index"],
                    "mode_label": labels.get(mode["index"], str(mode["index"])),
                    "mode_hz": mode["frequency_hz"],
                    "kind": mode["kind"],
                    "error_hz": error,
                    "error_percent": 100.0 * error / mode["frequency_hz"],
                }
            )
        else:
            out["unmatched"].append({"peak_hz": f, "nearest_mode_hz": mode["frequency_hz"]})
    return out


def classification_lines(
    classified: dict[str, list[dict[str, Any]]], indent: str = "  "
) -> list[str]:
    """The text form of :func:`classify_against_modes`: identified modes with their errors,
    then confirmed peaks that match no mode, then tentative peaks, each apart."""
    lines: list[str] = []
    if classified["identified"]:
        lines.append(f"{indent}identified (confirmed, a mode within {MATCH_FRACTION:.0%}):")
        lines += [
            f"{indent}  {row['peak_hz']:8.4f} Hz = {row['mode_label']} {row['mode_hz']:.4f} Hz "
            f"({row['error_percent']:+.2f} %)"
            for row in classified["identified"]
        ]
    else:
        lines.append(f"{indent}identified: none")
    for row in classified["unmatched"]:
        nearest = row["nearest_mode_hz"]
        where = f"nearest mode {nearest:.4f} Hz" if nearest is not None else "no modes known"
        lines.append(f"{indent}confirmed, matches no mode: {row['peak_hz']:.4f} Hz ({where})")
    if classified["tentative"]:
        found = ", ".join(f"{row['peak_hz']:.4f} Hz" for row in classified["tentative"])
        lines.append(f"{indent}tentative (not identified): {found}")
    return lines
