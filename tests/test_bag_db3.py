"""sqlite3 (``.db3``) rosbag2 bags, as ``rosbags-convert`` writes them from the sample bag:
``vbi info`` counts what it counts on the MCAP original, ``vbi identify`` finds the same
frequencies, and the reader gives the same messages; rosbag2's message compression too."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from vbi_ros.bag import BagReader
from vbi_ros.cli.main import main

from tests.conftest import REPO
from tests.test_bag_cli import SETTINGS
from tests.test_bag_roundtrip import write_drive_bag
from tests.test_cli import assert_one_line_error, vbi

SAMPLE = REPO / "bags" / "kph_72kmh_crosswind"
CONVERT = Path(sys.executable).with_name("rosbags-convert")


def convert(source: Path, target: Path, *options: str) -> Path:
    """``source`` as an sqlite3 rosbag2 bag at ``target`` (rosbags' own converter)."""
    subprocess.run(
        [
            str(CONVERT),
            *("--src", str(source), "--dst", str(target), "--dst-storage", "sqlite3"),
            *options,
        ],
        check=True,
        capture_output=True,
    )
    return target


@pytest.fixture(scope="module")
def db3_sample(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return convert(SAMPLE, tmp_path_factory.mktemp("db3") / "kph")


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict[str, object]:
    code = main([*argv, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    data: dict[str, object] = json.loads(out)
    return data


def test_info_counts_the_same_per_topic_as_on_the_mcap_original(
    db3_sample: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert next(db3_sample.glob("*.db3"))
    mcap = run_json(capsys, "info", str(SAMPLE))
    db3 = run_json(capsys, "info", str(db3_sample))
    assert db3["storage"] == "sqlite3" and mcap["storage"] == "mcap"
    assert db3["complete"] and not db3["warnings"]
    for key in ("messages", "start_s", "end_s", "duration_s"):
        assert db3[key] == mcap[key], key
    assert db3["topics"] == mcap["topics"]  # names, types, counts, rates, QoS


def test_identify_finds_the_same_frequencies(
    db3_sample: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mcap = run_json(capsys, "identify", str(SAMPLE))
    db3 = run_json(capsys, "identify", str(db3_sample))
    assert db3["result"] == mcap["result"]
    assert db3["finals"] == mcap["finals"] and db3["identification"] == mcap["identification"]
    assert db3["truth"] == mcap["truth"]


def test_the_reader_gives_the_same_messages_and_topics(db3_sample: Path) -> None:
    mcap, db3 = BagReader(SAMPLE), BagReader(db3_sample)
    assert db3.file_paths == [next(db3_sample.glob("*.db3"))]
    for name, topic in mcap.topics.items():
        other = db3.topics[name]
        assert (other.msgtype, other.type_hash, other.offered_qos) == (
            topic.msgtype,
            topic.type_hash,
            topic.offered_qos,
        )
    window = {"start_ns": 10_000_000_000, "end_ns": 12_000_000_000}
    picked = ["/vehicle/imu/data_raw", "/bridge/modes", "/wind/field"]
    for kwargs in ({}, {"topics": picked, **window}):
        got = [(m.topic, m.log_time_ns, m.data) for m in db3.messages(**kwargs)]  # type: ignore[arg-type]
        want = [(m.topic, m.log_time_ns, m.data) for m in mcap.messages(**kwargs)]  # type: ignore[arg-type]
        assert [t for _, t, _ in got] == sorted(t for _, t, _ in got)  # log-time order
        assert sorted(got) == sorted(want)  # equal times may come in another order
    decode = db3.decoder()
    modes = next(db3.messages(topics=["/bridge/modes"]))
    assert len(decode(modes).modes) > 0


def test_a_message_compressed_db3_bag_and_a_bare_db3_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    source = tmp_path / "drive"
    counts = write_drive_bag(source)
    compressed = convert(
        source, tmp_path / "zstd", "--compress", "zstd", "--compress-mode", "message"
    )
    whole = run_json(capsys, "identify", str(source), *SETTINGS)
    for bag in (compressed, next(convert(source, tmp_path / "plain").glob("*.db3"))):
        assert {n: t.count for n, t in BagReader(bag).topics.items()} == counts
        assert run_json(capsys, "identify", str(bag), *SETTINGS)["result"] == whole["result"]


def test_a_file_that_is_not_an_sqlite3_bag_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "notes.db3"
    bad.write_text("hello\n" * 100)
    assert_one_line_error(vbi("info", str(bad)), str(bad), "sqlite3 bag")
