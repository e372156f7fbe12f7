"""sqlite3 (``.db3``) rosbag2 bags, as ``rosbags-convert`` writes them from the sample bag:
``vbi info`` counts what it counts on the MCAP original, ``vbi identify`` finds the same
frequencies, and the reader gives the same messages; rosbag2's message compression too;
``vbi compare`` gives the same verdict on db3 copies of two campaigns, and ``vbi play``
republishes a db3 bag's messages byte for byte. MCAP bags that rosbag2 compressed file by
file are read through rosbags too."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from vbi_ros import names
from vbi_ros.bag import BagReader
from vbi_ros.cli.main import main

from tests.conftest import REPO
from tests.ros.conftest import Watched
from tests.ros.test_player import recorder
from tests.ros.test_recorder import counts_in
from tests.test_bag_cli import SETTINGS
from tests.test_bag_roundtrip import write_drive_bag
from tests.test_cli import assert_one_line_error, vbi
from tests.test_compare_cli import ARGS as COMPARE_ARGS
from tests.test_compare_cli import write_campaign_bag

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


def test_a_file_compressed_mcap_bag_reads_as_its_original(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """rosbag2's ``--compression-mode file`` on MCAP storage: each file zstd-compressed
    whole (``NAME.mcap.zstd``), read through rosbags."""
    source = tmp_path / "drive"
    counts = write_drive_bag(source)
    bag = tmp_path / "whole"
    subprocess.run(
        [
            *(str(CONVERT), "--src", str(source), "--dst", str(bag), "--dst-storage", "mcap"),
            *("--compress", "zstd", "--compress-mode", "file"),
        ],
        check=True,
        capture_output=True,
    )
    assert [p.name for p in bag.glob("*.mcap*")] == ["whole.mcap.zstd"]
    info = run_json(capsys, "info", str(bag))
    assert info["storage"] == "mcap" and info["complete"] and not info["warnings"]
    assert {t["name"]: t["count"] for t in info["topics"]} == counts  # type: ignore[union-attr]
    reader, original = BagReader(bag), BagReader(source)
    assert reader.compression == "zstd"
    assert [(m.topic, m.log_time_ns, m.data) for m in reader.messages()] == [
        (m.topic, m.log_time_ns, m.data) for m in original.messages()
    ]
    want = run_json(capsys, "identify", str(source), *SETTINGS)
    assert run_json(capsys, "identify", str(bag), *SETTINGS)["result"] == want["result"]


def test_a_file_that_is_not_an_sqlite3_bag_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "notes.db3"
    bad.write_text("hello\n" * 100)
    assert_one_line_error(vbi("info", str(bad)), str(bad), "sqlite3 bag")


def test_compare_gives_the_same_verdict_on_db3_copies(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mcap = {}
    for name, tone, seed in (("before", 0.8, 1), ("lower", 0.76, 3)):
        write_campaign_bag(tmp_path / name, tone, seed)
        mcap[name] = tmp_path / name
    db3 = {name: convert(path, tmp_path / f"{name}_db3") for name, path in mcap.items()}
    assert all(next(path.glob("*.db3")) for path in db3.values())
    want = run_json(capsys, "compare", str(mcap["before"]), str(mcap["lower"]), *COMPARE_ARGS)
    got = run_json(capsys, "compare", str(db3["before"]), str(db3["lower"]), *COMPARE_ARGS)
    assert got["passes"] == want["passes"] == [6, 6]
    assert got["changes"] == want["changes"]
    assert any(row["significant"] for row in got["changes"])  # 0.8 -> 0.76 Hz is found


@pytest.mark.ros
def test_play_republishes_a_db3_bag_byte_for_byte(ros_env: dict[str, str], tmp_path: Path) -> None:
    started: list[Watched] = []

    def spawn(args: list[str]) -> Watched:
        started.append(Watched(args, ros_env))
        return started[-1]

    try:
        _play_and_compare(spawn, tmp_path)
    finally:
        for proc in reversed(started):
            proc.stop()


def _play_and_compare(spawn: Callable[[list[str]], Watched], tmp_path: Path) -> None:
    source = tmp_path / "drive"
    counts = write_drive_bag(source)
    db3 = convert(source, tmp_path / "drive_db3")
    topics = [names.IMU, names.ODOMETRY, names.BRIDGE_MODES]
    # The player waits for a subscriber of each topic; the recorder subscribes once it sees
    # the player's publishers.
    player = spawn(
        [
            *("-m", "vbi_ros.cli.main", "play", str(db3), "--rate", "20"),
            *("--topics", *topics, "--wait-for", *topics, "--json", "--quiet"),
        ]
    )
    listener = recorder(spawn, tmp_path / "replayed", topics)
    assert player.exit_code("vbi play") == 0, "\n".join(player.lines[-20:])
    result = json.loads(next(line for line in player.lines if line.startswith("{")))
    assert result["published"] == {t: counts[t] for t in topics}
    listener.wait_for(
        lambda line: all(counts_in(line).get(t) == counts[t] for t in topics),
        "every replayed message recorded",
    )
    assert listener.stop() == 0
    original, replayed = BagReader(source), BagReader(tmp_path / "replayed")
    for topic in topics:
        sent = [m.data for m in original.messages(topics=[topic])]
        assert [m.data for m in replayed.messages(topics=[topic])] == sent, topic
