"""``vbi info``, ``vbi identify`` and ``vbi bag reindex``: results, and bad input as one line."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
from mcap.writer import Writer
from vbi_ros import names
from vbi_ros.bag import BagWriter
from vbi_ros.cli.main import main

from tests.test_bag_roundtrip import ESTIMATOR, TONE_HZ, write_drive_bag
from tests.test_cli import assert_one_line_error, vbi

SETTINGS = [arg for key, value in ESTIMATOR.items() for arg in ("--set", f"{key}={value}")]


@pytest.fixture(scope="module")
def drive_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cli") / "drive"
    write_drive_bag(path)
    return path


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_info_lists_topics_counts_rates_and_duration(
    drive_bag: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run(capsys, "info", str(drive_bag), "--json")
    assert code == 0, err
    data = json.loads(out)
    topics = {t["name"]: t for t in data["topics"]}
    assert topics[names.IMU]["count"] == 450
    assert topics[names.IMU]["rate_hz"] == pytest.approx(100.0)
    assert topics[names.IMU]["type"] == "sensor_msgs/msg/Imu"
    assert topics[names.BRIDGE_MODES]["durability"] == "transient_local"
    assert data["duration_s"] == pytest.approx(4.49)
    assert data["complete"] and not data["warnings"]


def test_identify_finds_the_tone_and_compares_it_with_the_modes(
    drive_bag: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run(capsys, "identify", str(drive_bag), *SETTINGS, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["crossings"] == 1 and data["result"]["final"]
    peak = data["result"]["peaks"][0]["frequency_hz"]
    assert peak == pytest.approx(TONE_HZ, abs=0.1)  # 2 s record: 0.5 Hz bins, interpolated
    found = data["identification"]
    first = data["result"]["peaks"][0]
    if first["confirmed"]:  # a confirmed peak at the tone is the lateral mode placed there
        (row,) = [r for r in found["identified"] if r["peak_hz"] == peak]
        assert (row["mode_index"], row["kind"]) == (2, "lateral")
        assert row["error_hz"] == pytest.approx(peak - TONE_HZ)
    else:  # a tentative one is listed apart, with no mode and no error
        assert {"peak_hz": peak, "snr_db": first["snr_db"]} in found["tentative"]


def test_identify_on_a_cut_bag_warns_and_gives_the_partial_result(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "cut"
    write_drive_bag(path)
    (path / "metadata.yaml").unlink()
    mcap = path / "cut_0.mcap"
    mcap.write_bytes(mcap.read_bytes()[:-3000])
    before = hashlib.sha256(mcap.read_bytes()).hexdigest()
    code, out, err = run(capsys, "identify", str(path), *SETTINGS, "--json")
    assert code == 0, err
    assert "warning" in err and "not closed properly" in err and "Traceback" not in err
    assert json.loads(out)["imu_samples"] > 0
    assert hashlib.sha256(mcap.read_bytes()).hexdigest() == before


def test_reindex_command_writes_a_new_complete_bag(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "cut"
    counts = write_drive_bag(path)
    (path / "metadata.yaml").unlink()
    out_path = tmp_path / "fixed"
    code, out, err = run(capsys, "bag", "reindex", str(path), "-o", str(out_path), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["counts"] == counts  # the summary was intact; only metadata.yaml was gone
    code, out, err = run(capsys, "info", str(out_path), "--json")
    assert code == 0 and json.loads(out)["complete"] and not err


def foreign_mcap(path: Path) -> Path:
    """An MCAP file of another world: json messages, no ros2 profile."""
    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="test")
        schema = writer.register_schema("T", "jsonschema", b"{}")
        channel = writer.register_channel("/t", "json", schema)
        writer.add_message(channel, log_time=1, data=b"{}", publish_time=1)
        writer.finish()
    return path


def make_bad(kind: str, tmp: Path) -> Path:
    """A path of one kind of bad input."""
    if kind == "missing":
        return tmp / "nosuch"
    if kind == "empty_dir":
        (tmp / "empty").mkdir()
        return tmp / "empty"
    if kind == "empty_file":
        (tmp / "empty.mcap").write_bytes(b"")
        return tmp / "empty.mcap"
    if kind == "not_mcap":
        (tmp / "notes.mcap").write_text("hello\n" * 100)
        return tmp / "notes.mcap"
    if kind == "sqlite3":
        (tmp / "old").mkdir()
        (tmp / "old" / "metadata.yaml").write_text(
            "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n"
            "  relative_file_paths: [old_0.db3]\n"
        )
        (tmp / "old" / "old_0.db3").write_bytes(b"SQLite format 3\x00")
        return tmp / "old"
    if kind == "ros1":
        (tmp / "x.bag").write_bytes(b"#ROSBAG V2.0\n")
        return tmp / "x.bag"
    return foreign_mcap(tmp / "foreign.mcap")


BAD = {
    "missing": "no such bag",
    "empty_dir": "not a bag",
    "empty_file": "empty file",
    "not_mcap": "not an MCAP file",
    "sqlite3": "cannot open the sqlite3 bag",
    "ros1": "ROS 1 bag",
    "foreign": "is not ros2",
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_bad_bags_end_with_one_line_and_status_2(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = make_bad(kind, tmp_path)
    before = path.read_bytes() if path.is_file() else None
    for command in ("info", "identify", "play"):
        code, out, err = run(capsys, command, str(path))
        assert code == 2, (command, out, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and BAD[kind] in lines[0] and str(path) in lines[0], lines
    if before is not None:
        assert path.read_bytes() == before


def test_identify_on_a_bag_without_imu_names_the_topic(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    writer = BagWriter(tmp_path / "noimu")
    writer.add_topic(names.ODOMETRY, "nav_msgs/msg/Odometry")
    writer.close()
    code, _out, err = run(capsys, "identify", str(tmp_path / "noimu"))
    assert code == 2
    assert err.strip().splitlines() == [
        f"vbi identify: {tmp_path / 'noimu'}: no {names.IMU} messages in the bag "
        f"(topics: {names.ODOMETRY})"
    ]


def test_a_real_process_prints_no_traceback_on_a_bad_bag(tmp_path: Path) -> None:
    assert_one_line_error(vbi("info", str(make_bad("not_mcap", tmp_path))), "not an MCAP file")


def test_a_bad_estimator_setting_is_one_line(
    drive_bag: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _out, err = run(capsys, "identify", str(drive_bag), "--set", "window_s=-1")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "window_s" in err
