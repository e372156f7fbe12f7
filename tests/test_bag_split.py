"""A bag split into several MCAP files (by duration or size), with chunk compression: it reads
as one bag in rosbags, the mcap library (each file alone), our reader and ``vbi identify``;
``metadata.yaml`` lists each file as rosbag2 does; a writer killed after a split leaves every
closed file complete and the bag salvageable."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from vbi_ros import names
from vbi_ros.bag import BagError, BagReader, BagWriter, reindex
from vbi_ros.bag.errors import BagWriteError
from vbi_ros.bag.recover import _add_topics
from vbi_ros.bag.writer import METADATA_FILE
from vbi_ros.cli.common import CliError
from vbi_ros.cli.launch import record_parameters
from vbi_ros.cli.main import main

from tests.ros.conftest import mcap_counts, reader_counts, rosbags_counts
from tests.test_bag_cli import SETTINGS
from tests.test_bag_roundtrip import write_drive_bag


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, int]]:
    """The synthetic 4.5 s crossing of the roundtrip tests, in one file."""
    path = tmp_path_factory.mktemp("split") / "drive"
    return path, write_drive_bag(path)


def copy(source: Path, target: Path, *, close: bool = True, **options: object) -> BagWriter:
    """``source``'s messages, in order, through a writer with ``options``."""
    reader = BagReader(source)
    writer = BagWriter(target, chunk_size_bytes=8 * 1024, **options)  # type: ignore[arg-type]
    _add_topics(writer, reader.topics.values())
    for message in reader.messages():
        writer.write(message.topic, message.log_time_ns, message.data)
    if close:
        writer.close()
    return writer


def rows(bag: Path) -> list[tuple[str, int, bytes]]:
    return [(m.topic, m.log_time_ns, m.data) for m in BagReader(bag).messages()]


def test_a_split_by_duration_reads_as_one_bag_everywhere(
    drive: tuple[Path, dict[str, int]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    source, counts = drive
    bag = tmp_path / "split"
    copy(source, bag, max_bag_duration_s=1.0, compression="lz4")
    files = sorted(p.name for p in bag.glob("*.mcap"))
    assert files == [f"split_{i}.mcap" for i in range(5)]  # 0..1.0 s, 1.01..2.01 s, ...
    assert rosbags_counts(bag) == mcap_counts(bag) == reader_counts(bag) == counts
    assert rows(bag) == rows(source)  # same messages, same order, across the files
    info = yaml.safe_load((bag / METADATA_FILE).read_text())["rosbag2_bagfile_information"]
    assert info["relative_file_paths"] == files
    assert sum(f["message_count"] for f in info["files"]) == info["message_count"]
    for entry in info["files"]:
        # Each file alone: every channel registered, its own summary, lz4 chunks.
        with (bag / entry["path"]).open("rb") as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            assert summary is not None and summary.statistics is not None
            assert {c.topic for c in summary.channels.values()} == set(counts)
            assert {c.compression for c in summary.chunk_indexes} == {"lz4"}
            stats = summary.statistics
            assert stats.message_count == entry["message_count"]
            start = entry["starting_time"]["nanoseconds_since_epoch"]
            assert stats.message_start_time == start
            assert stats.message_end_time - start == entry["duration"]["nanoseconds"]
            assert entry["duration"]["nanoseconds"] <= 1_000_000_000
    code = main(["identify", str(source), *SETTINGS, "--json"])
    whole = json.loads(capsys.readouterr().out)
    code += main(["identify", str(bag), *SETTINGS, "--json"])
    split = json.loads(capsys.readouterr().out)
    assert code == 0
    assert split["result"] == whole["result"] and split["estimates"] == whole["estimates"]
    assert main(["info", str(bag), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["files"]) == 5 and data["complete"] and not data["warnings"]
    assert {t["name"]: t["count"] for t in data["topics"]} == counts


def test_a_split_by_size_keeps_each_file_near_the_size(
    drive: tuple[Path, dict[str, int]], tmp_path: Path
) -> None:
    source, counts = drive
    bag = tmp_path / "sized"
    limit = 64 * 1024
    writer = copy(source, bag, max_bag_size_bytes=limit)
    sizes = [p.stat().st_size for p in writer.file_paths]
    assert len(sizes) > 3
    biggest = max(len(m.data) for m in BagReader(source).messages())
    # The data reach the size; a message, the message indexes and the summary come on top.
    assert all(limit <= s <= limit + biggest + 32 * 1024 for s in sizes[:-1]), sizes
    assert rosbags_counts(bag) == mcap_counts(bag) == reader_counts(bag) == counts


@pytest.mark.parametrize("compression", ["none", "lz4", "zstd"])
def test_chunks_carry_the_compression_asked_for(
    drive: tuple[Path, dict[str, int]], tmp_path: Path, compression: str
) -> None:
    source, counts = drive
    bag = tmp_path / compression
    copy(source, bag, compression=compression)
    reader = BagReader(bag)
    assert reader.compression == ("" if compression == "none" else compression)
    assert reader_counts(bag) == rosbags_counts(bag) == counts


def test_the_default_is_no_compression(tmp_path: Path) -> None:
    writer = BagWriter(tmp_path / "plain")
    writer.add_topic(names.CLOCK, "rosgraph_msgs/msg/Clock")
    writer.write(names.CLOCK, 0, b"\x00\x01\x00\x00" + bytes(8))
    writer.close()
    with writer.file_path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and {c.compression for c in summary.chunk_indexes} == {""}


def test_a_writer_killed_after_a_split_leaves_the_closed_files_complete(
    drive: tuple[Path, dict[str, int]], tmp_path: Path
) -> None:
    source, counts = drive
    bag = tmp_path / "killed"
    writer = copy(source, bag, close=False, max_bag_duration_s=2.0)
    writer.flush()  # then the process dies: no summary in the last file, no metadata.yaml
    assert len(writer.file_paths) == 3 and not (bag / METADATA_FILE).exists()
    for closed in writer.file_paths[:-1]:
        with closed.open("rb") as stream:
            assert make_reader(stream).get_summary() is not None
    reader = BagReader(bag)
    assert not reader.complete and reader_counts(bag) == counts
    assert any("not closed properly" in w for w in reader.warnings)
    result = reindex(bag, tmp_path / "whole")
    assert result.counts == counts and BagReader(result.output).complete
    assert rows(result.output) == rows(source)
    # Killed as it began a file: that empty file is left out, with a warning.
    (bag / "killed_3.mcap").write_bytes(b"")
    reader = BagReader(bag)
    assert reader_counts(bag) == counts
    assert any("killed_3.mcap" in w and "left out" in w for w in reader.warnings)


def test_files_are_read_in_the_order_of_their_index(
    drive: tuple[Path, dict[str, int]], tmp_path: Path
) -> None:
    source, _ = drive
    bag = tmp_path / "many"
    writer = copy(source, bag, close=False, max_bag_duration_s=0.3)
    writer.flush()
    assert len(writer.file_paths) > 10  # many_10.mcap sorts after many_9.mcap
    assert BagReader(bag).file_paths == writer.file_paths
    assert rows(bag) == rows(source)


def test_a_missing_listed_file_is_one_line(
    drive: tuple[Path, dict[str, int]], tmp_path: Path
) -> None:
    source, _ = drive
    bag = tmp_path / "gap"
    copy(source, bag, max_bag_duration_s=2.0)
    (bag / "gap_1.mcap").unlink()
    with pytest.raises(BagError, match=r"names gap_1\.mcap, which is missing"):
        BagReader(bag)


@pytest.mark.parametrize(
    ("options", "fragment"),
    [
        ({"max_bag_size_bytes": 100}, "at least 1024"),
        ({"max_bag_duration_s": -1.0}, "max_bag_duration_s"),
        ({"max_bag_duration_s": float("nan")}, "max_bag_duration_s"),
        ({"compression": "gzip"}, "compression 'gzip'"),
    ],
)
def test_bad_writer_options_are_one_line(
    tmp_path: Path, options: dict[str, object], fragment: str
) -> None:
    with pytest.raises(BagWriteError) as info:
        BagWriter(tmp_path / "bad", **options)  # type: ignore[arg-type]
    assert fragment in str(info.value) and "\n" not in str(info.value)
    assert not (tmp_path / "bad").exists()


def test_launch_maps_the_recording_options_to_recorder_parameters() -> None:
    args = argparse.Namespace(
        record="bag",
        topics=[],
        exclude_topics=["/diagnostics", "/wind/field/cloud"],
        regex=None,
        exclude_regex="^/rosout$",
        max_bag_size=1 << 20,
        max_bag_duration=10.0,
        compression="lz4",
    )
    assert record_parameters(args) == {
        "exclude_topics": ["/diagnostics", "/wind/field/cloud"],
        "exclude_regex": "^/rosout$",
        "max_bag_size_bytes": 1 << 20,
        "max_bag_duration_s": 10.0,
        "compression": "lz4",
    }
    with pytest.raises(CliError, match="--max-bag-size 10:"):
        record_parameters(argparse.Namespace(**{**vars(args), "max_bag_size": 10}))
    with pytest.raises(CliError, match="need --record"):
        record_parameters(argparse.Namespace(**{**vars(args), "record": None}))
