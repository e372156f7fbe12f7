"""The campaign's metrics on hand-made estimates and rows: a recorded stream's scores
(``vbi score``), their aggregate over streams, and the leaderboard's statistics over rows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.campaign.estimates import (
    RecordedEstimate,
    ScoreError,
    aggregate,
    score_stream,
)
from sim_core.campaign.leaderboard import first_last_statistics, pass_statistics, statistics
from sim_core.campaign.metrics import band, false_confirmations, mode_error, percentile
from sim_core.campaign.scoring import relative_errors

# A model with a vertical mode first: the lateral modes scored are 0.5 and 1.0 Hz.
MODES_HZ = [0.3, 0.5, 1.0, 2.0]
KINDS = ["vertical", "lateral", "lateral", "lateral"]


def _estimate(
    t_s: float, final: bool, confirmed: tuple[float, ...], tentative=()
) -> RecordedEstimate:
    return RecordedEstimate(round(t_s * 1e9), final, confirmed, tuple(tentative))


STREAM = [
    _estimate(10.0, False, (), (0.52,)),
    _estimate(20.0, False, (0.505,), ()),  # L1 confirmed here, during pass 1
    _estimate(30.0, True, (0.505, 1.5), (0.97,)),  # 1.5 Hz: no lateral mode within 5 %
    _estimate(40.0, True, (0.5, 0.99), ()),  # L2 confirmed in pass 2
]


def test_a_stream_is_scored_per_pass_against_the_first_two_modes_of_its_kind() -> None:
    score = score_stream(STREAM, MODES_HZ, KINDS, "lateral", 0.05)
    assert score["labels"] == ["L1", "L2"] and score["modes_hz"] == [0.5, 1.0]
    assert score["estimates"] == 4 and score["finals"] == 2
    one, two = score["by_passes"]
    # the nearest peak of any status (the campaign's errors), and the nearest confirmed one
    assert one["errors"] == pytest.approx([0.01, 0.03])
    assert one["confirmed_errors"] == pytest.approx([0.01, 0.495])  # 0.505 Hz, not 1.5
    assert one["detected"] == [True, False]
    assert one["false_confirmations_hz"] == [1.5]
    assert two["errors"] == pytest.approx([0.0, 0.01]) and two["detected"] == [True, True]
    assert two["false_confirmations_hz"] == []
    assert score["first_confirmation"] == [{"t_s": 20.0, "pass": 1}, {"t_s": 40.0, "pass": 2}]


def test_a_stream_without_a_peak_or_a_confirmation_says_none() -> None:
    stream = [_estimate(5.0, True, (), ())]
    score = score_stream(stream, MODES_HZ, KINDS, "lateral", 0.05)
    assert score["by_passes"][0]["errors"] == [None, None]
    assert score["first_confirmation"] == [None, None]


def test_a_model_without_the_channels_kind_is_refused() -> None:
    with pytest.raises(ScoreError, match="no lateral mode"):
        score_stream(STREAM, [1.0], ["vertical"], "lateral", 0.05)


def test_the_aggregate_counts_a_stream_with_fewer_finals_as_no_peak() -> None:
    full = score_stream(STREAM, MODES_HZ, KINDS, "lateral", 0.05)
    short = score_stream(STREAM[:3], MODES_HZ, KINDS, "lateral", 0.05)
    overall = aggregate([full, short, full])
    one, two = overall["by_passes"]
    assert one["detected"] == pytest.approx([1.0, 0.0])
    assert one["false"] == pytest.approx(1.0)
    # after two passes the short stream has no estimate: its error is "none", the largest
    assert two["median"][1] == pytest.approx(0.01)
    assert two["p90"][1] is None
    assert two["detected"] == pytest.approx([2 / 3, 2 / 3])
    assert overall["first_confirmation"][1]["confirmed"] == 2
    assert overall["first_confirmation"][0]["median_s"] == pytest.approx(20.0)


def test_percentiles_count_no_peak_as_the_largest_error() -> None:
    values = [0.01, 0.02, math.inf]
    assert percentile(values, 50) == pytest.approx(0.02)
    assert percentile(values, 90) == math.inf
    assert band([math.inf, math.inf, 0.1])[0] == math.inf
    assert mode_error([], 1.0) == math.inf
    assert false_confirmations([0.52, 2.5], [0.5, 1.0], 0.05) == [2.5]
    assert false_confirmations([0.52], [], 0.05) == [0.52]


def test_the_campaigns_errors_are_the_metrics_errors() -> None:
    assert relative_errors([0.49, 1.1], [0.5, 1.0]) == [
        mode_error([0.49, 1.1], m) for m in (0.5, 1.0)
    ]
    assert relative_errors([], [0.5]) == [None]


def _row(confirmed: list[float], tentative: list[float], status: str = "ok") -> dict:
    peaks = {"confirmed_hz": confirmed, "tentative_hz": tentative}
    return {
        "key": "k",
        "status": status,
        "n_passes": 2,
        "modes_hz": {"lateral": [0.5, 1.0]},
        "by_passes": {"lateral": {"exact": {"estimator": {"1": peaks, "2": peaks}}}},
        "errors": {"lateral": {"estimator": {"first": [0.01, None], "last": [0.002, 0.04]}}},
    }


def test_pass_statistics_read_by_passes_of_the_finished_rows() -> None:
    rows = [
        _row([0.51], [0.97]),
        _row([0.5, 1.3], []),
        _row([], [], status="failed"),
    ]
    stats = pass_statistics(rows, "lateral", 0.05, lambda row: [0.5, 1.0])
    assert set(stats) == {("exact", "estimator", 1), ("exact", "estimator", 2)}
    s = stats[("exact", "estimator", 1)]
    assert s.errors.shape == (2, 2)  # the failed run is left out
    np.testing.assert_allclose(s.errors, [[0.02, 0.03], [0.0, 0.3]])
    np.testing.assert_array_equal(s.hits, [[True, False], [True, False]])
    assert s.false is not None
    np.testing.assert_array_equal(s.false, [False, True])


def test_without_by_passes_the_first_and_last_pass_rows_are_used() -> None:
    rows = [_row([], []), _row([], [])]
    for row in rows:
        del row["by_passes"]
    stats = first_last_statistics(rows, "lateral", ["estimator"], 0.03)
    assert set(stats) == {("exact", "estimator", 1), ("exact", "estimator", 2)}
    first = stats[("exact", "estimator", 1)]
    assert first.false is None
    np.testing.assert_array_equal(first.hits[:, 0], [True, True])
    assert np.isinf(first.errors[:, 1]).all()
    last = statistics(rows, "lateral", ["estimator"], 0.03, lambda row: [])
    np.testing.assert_array_equal(last[("exact", "estimator", 2)].hits, [[True, False]] * 2)
