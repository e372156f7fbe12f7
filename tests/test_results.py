"""What an estimate may claim (vbi_ros.results.classify_against_modes): identified modes,
confirmed peaks that match none, tentative peaks, each apart."""

from __future__ import annotations

import pytest
from vbi_ros.results import classification_lines, classify_against_modes, mode_labels

MODES = [
    {"index": 0, "frequency_hz": 0.321, "kind": "vertical"},
    {"index": 1, "frequency_hz": 0.634, "kind": "lateral"},
    {"index": 2, "frequency_hz": 0.658, "kind": "torsional"},
    {"index": 3, "frequency_hz": 1.146, "kind": "lateral"},
]


def peak(f: float, confirmed: bool) -> dict[str, object]:
    return {"frequency_hz": f, "confirmed": confirmed, "snr_db": 9.0}


def test_the_labels_count_each_kind_in_frequency_order() -> None:
    assert mode_labels(MODES) == {0: "V1", 1: "L1", 2: "T1", 3: "L2"}


def test_a_confirmed_peak_near_a_mode_of_the_channel_is_identified_with_its_error() -> None:
    out = classify_against_modes([peak(0.640, True)], MODES, "lateral")
    (row,) = out["identified"]
    assert (row["mode_label"], row["mode_index"]) == ("L1", 1)
    assert row["error_percent"] == pytest.approx(100 * (0.640 - 0.634) / 0.634)
    assert out["unmatched"] == [] and out["tentative"] == []


def test_a_confirmed_peak_far_from_every_mode_of_the_channel_gets_no_error() -> None:
    # 0.66 Hz is 4 % from L1: identified; 1.62 Hz is 41 % from L2: matched to nothing
    out = classify_against_modes([peak(0.66, True), peak(1.62, True)], MODES, "lateral")
    assert [r["peak_hz"] for r in out["identified"]] == [0.66]
    assert out["unmatched"] == [{"peak_hz": 1.62, "nearest_mode_hz": 1.146}]


def test_a_tentative_peak_is_listed_apart_without_mode_or_error() -> None:
    out = classify_against_modes([peak(1.146, False)], MODES, "lateral")
    assert out["identified"] == [] and out["tentative"] == [{"peak_hz": 1.146, "snr_db": 9.0}]
    text = "\n".join(classification_lines(out))
    assert "identified: none" in text and "tentative (not identified): 1.1460 Hz" in text
    assert "%" not in text.split("tentative")[1]


def test_without_modes_a_confirmed_peak_cannot_be_identified() -> None:
    out = classify_against_modes([peak(0.634, True)], [], "lateral")
    assert out["unmatched"] == [{"peak_hz": 0.634, "nearest_mode_hz": None}]
    assert "no modes known" in "\n".join(classification_lines(out))
