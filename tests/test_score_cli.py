"""``vbi score``: the sample bag's recorded live estimates scored against its /bridge/modes,
checked against ``vbi identify``'s independent classification of the same final estimate;
bad input in one line with exit status 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from vbi_ros import names
from vbi_ros.bag import BagReader
from vbi_ros.bag.recover import canonical_copy
from vbi_ros.cli.main import main

from tests.conftest import REPO

SAMPLE_BAG = REPO / "bags" / "kph_72kmh_crosswind"


def vbi(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """``vbi ARGS`` in this process (its imports once for the file): status, stdout, stderr."""
    capsys.readouterr()
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def _json(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    code, out, err = vbi(capsys, *args, "--json")
    assert code == 0, err
    return json.loads(out)


def refused(done: tuple[int, str, str], *fragments: str) -> None:
    code, _, err = done
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


def test_the_sample_bags_live_estimates_score_as_identify_classifies_them(
    capsys: pytest.CaptureFixture[str],
) -> None:
    score = _json(capsys, "score", str(SAMPLE_BAG))
    (bag,) = score["bags"]
    identified = _json(capsys, "identify", str(SAMPLE_BAG))
    # the same final estimate: the live node's, recorded, and identify's replay of it
    final = identified["finals"][-1]
    assert bag["finals"] == len(identified["finals"])
    assert bag["estimates"] == identified["estimates"]
    last = bag["by_passes"][-1]
    assert sorted(last["confirmed_hz"] + last["tentative_hz"]) == sorted(
        p["frequency_hz"] for p in final["peaks"]
    )
    lateral = [m for m in identified["truth"]["modes"] if m["kind"] == "lateral"]
    assert bag["modes_hz"] == [m["frequency_hz"] for m in lateral[:2]]
    claimed = {row["mode_label"] for row in identified["identification"]["identified"]}
    assert [label in claimed for label in bag["labels"]] == last["detected"]
    unmatched = sorted(row["peak_hz"] for row in identified["identification"]["unmatched"])
    assert sorted(last["false_confirmations_hz"]) == unmatched
    peaks = [p["frequency_hz"] for p in final["peaks"]]
    for mode, error in zip(bag["modes_hz"], last["errors"], strict=True):
        assert error == pytest.approx(min(abs(f - mode) for f in peaks) / mode, rel=1e-12)
    # one bag: the aggregate is that bag's
    overall = score["overall"]
    assert overall["streams"] == 1
    assert overall["by_passes"][-1]["median"] == last["errors"]
    assert overall["by_passes"][-1]["detected"] == [float(d) for d in last["detected"]]


def test_two_bags_aggregate(capsys: pytest.CaptureFixture[str]) -> None:
    score = _json(capsys, "score", str(SAMPLE_BAG), str(SAMPLE_BAG))
    assert score["overall"]["streams"] == 2
    assert score["bags"][0]["by_passes"] == score["bags"][1]["by_passes"]
    code, out, _ = vbi(capsys, "score", str(SAMPLE_BAG), str(SAMPLE_BAG))
    assert code == 0 and "over 2 bags" in out


def test_bad_input_is_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    not_a_bag = tmp_path / "notes"
    not_a_bag.mkdir()
    (not_a_bag / "a.txt").write_text("not a bag\n", encoding="utf-8")
    refused(vbi(capsys, "score", str(not_a_bag)))
    refused(
        vbi(capsys, "score", str(SAMPLE_BAG), "--topic", "/nope"), "no /nope messages", "topics:"
    )
    refused(
        vbi(capsys, "score", str(SAMPLE_BAG), "--topic", names.IMU),
        names.IMU,
        "vbi_interfaces/msg/FrequencyEstimate",
    )
    refused(
        vbi(
            capsys,
            "score",
            str(SAMPLE_BAG),
            "--channel",
            "vertical",
            "--topic",
            names.LATERAL_FREQUENCIES,
        ),
        "'lateral' estimates",
    )
    refused(vbi(capsys, "score", str(SAMPLE_BAG), "--hit-fraction", "2"), "--hit-fraction")
    without = tmp_path / "without_modes"
    canonical_copy(SAMPLE_BAG, without, exclude_topics=(names.BRIDGE_MODES,))
    assert names.BRIDGE_MODES not in BagReader(without).topics
    refused(vbi(capsys, "score", str(without)), "no /bridge/modes messages")
