"""Issue #20's hostile inputs to the ``vbi`` command (items 1, 5, 7, 9): each ends with one
line naming the option, file, topic or value, exit status 2, and no partial output."""

from __future__ import annotations

import errno
import json
import os
import shutil
import subprocess
import sys
import time
import tracemalloc
import uuid
from pathlib import Path
from typing import Any, BinaryIO, ClassVar, cast

import numpy as np
import pytest
from mcap.reader import SeekingReader
from mcap.stream_reader import StreamReader
from mcap.writer import Writer
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from std_msgs.msg import String
from vbi_ros import conversions, names
from vbi_ros.bag import BagReader, BagWriter
from vbi_ros.bag import reader as reader_module
from vbi_ros.cli.main import main

from sim_core import scenario as scenario_module
from sim_core.config import from_mapping
from sim_core.errors import ConfigError
from sim_core.identify.tracker import CHANNEL_AXIS, EstimatorConfig
from sim_core.vbi.budget import (
    MemoryBudgetError,
    check_crossing_memory,
    crossing_memory,
    format_bytes,
)
from tests.test_bag_roundtrip import ESTIMATOR, write_drive_bag


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_line(code: int, err: str, *fragments: str) -> str:
    """The error line of a refused command (status 2, one line, every fragment in it)."""
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


@pytest.fixture(scope="module")
def drive_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("reliability") / "drive"
    write_drive_bag(path)
    return path


def scenario_file(tmp_path: Path, text: str, name: str = "s.toml") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


# ---- item 1: unbounded memory -------------------------------------------------------------


@pytest.mark.parametrize("command", [["simulate"], ["plot", "simulate"]])
def test_a_run_that_does_not_fit_in_memory_is_refused_before_it_starts(
    command: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / ("run" if command == ["simulate"] else "run.png")
    start = time.monotonic()
    code, _, err = run(capsys, *command, "--duration", "1e15", "--out", str(out), "--quiet")
    line = one_line(code, err, "needs about", "available", "1e+15 s")
    assert "TB" in line
    assert time.monotonic() - start < 60.0  # refused up front, not after filling memory
    assert not out.exists()


def test_a_scenario_duration_that_does_not_fit_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = scenario_file(tmp_path, "[solver]\nduration_s = 1e12\n")
    code, _, err = run(capsys, "simulate", "--scenario", path, "--out", str(tmp_path / "o"))
    one_line(code, err, "needs about", "available")


def test_a_crawling_test_car_is_refused_at_load_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = scenario_file(tmp_path, "[test_car]\nspeed_mps = 1e-3\n")
    code, _, err = run(capsys, "simulate", "--scenario", path, "--out", str(tmp_path / "o"))
    one_line(code, err, "s.toml", "speed_mps", ">= 0.5")


def test_the_budget_names_both_figures() -> None:
    scenario = scenario_module.preset("kph")
    with pytest.raises(MemoryBudgetError, match=r"needs about \d+ MB .*, 1\.0 MB available"):
        check_crossing_memory(scenario, available=1e6)
    assert check_crossing_memory(scenario, available=1e12).total_bytes > 0
    passes = scenario.replace(test_car=scenario.test_car.replace(passes=1000, pass_gap_s=3600))
    assert crossing_memory(passes).total_bytes > 100 * crossing_memory(scenario).total_bytes
    assert format_bytes(41.2e9) == "41 GB" and format_bytes(2.5e6) == "2.5 MB"
    streamed = crossing_memory(scenario, duration_s=3600.0, offline=False)  # the live node
    assert streamed.terms["record"] == streamed.terms["wind"] == 0.0
    with pytest.raises(MemoryBudgetError):
        check_crossing_memory(scenario, duration_s=1e15, offline=False)


@pytest.mark.parametrize(("preset", "duration_s"), [("yang2004", None), ("kph", 0.5)])
def test_the_budget_matches_what_a_run_allocates(preset: str, duration_s: float | None) -> None:
    """Within a factor of two of tracemalloc's peak (numpy's buffers included); KPH's wind
    field on 52 stations to keep the test short (the field's terms scale with them)."""
    from sim_core.bridges import build_bridge
    from sim_core.vbi.simulate import run_crossing

    scenario = scenario_module.preset(preset)
    if scenario.wind.enabled:
        scenario = scenario.replace(wind=scenario.wind.replace(n_points=52))
    model = build_bridge(scenario.bridge)
    estimate = crossing_memory(scenario, duration_s=duration_s, model=model).total_bytes
    run_crossing(scenario, model=model, duration_s=0.05)  # compiled kernels, caches
    tracemalloc.start()
    try:
        run_crossing(scenario, model=model, duration_s=duration_s)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert 0.5 * peak < estimate < 2.0 * peak, (format_bytes(estimate), format_bytes(peak))


# ---- item 5: tracebacks instead of one line -----------------------------------------------


@pytest.fixture(scope="module")
def string_imu_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A bag whose IMU topic holds std_msgs/String (and real odometry)."""
    path = tmp_path_factory.mktemp("reliability") / "string_imu"
    writer = BagWriter(path)
    writer.add_topic(names.IMU, "std_msgs/msg/String")
    writer.add_topic(names.ODOMETRY, "nav_msgs/msg/Odometry")
    for i in range(20):
        t_ns = i * 10_000_000
        writer.write(names.IMU, t_ns, serialize_message(String(data="not an imu")))
        odom = Odometry()
        odom.header.stamp = conversions.ns_to_time(t_ns)
        writer.write(names.ODOMETRY, t_ns, serialize_message(odom))
    writer.close()
    return path


def test_identify_and_compare_name_a_topic_of_the_wrong_type(
    string_imu_bag: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(capsys, "identify", str(string_imu_bag))
    one_line(code, err, str(string_imu_bag), names.IMU, "std_msgs/msg/String", "Imu")
    code, _, err = run(capsys, "compare", str(string_imu_bag), str(string_imu_bag), "--quiet")
    one_line(code, err, names.IMU, "std_msgs/msg/String")


def test_play_names_a_channel_without_schema(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "noschema.mcap"
    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2")
        channel = writer.register_channel(topic="/foo", message_encoding="cdr", schema_id=0)
        writer.add_message(channel, log_time=0, data=b"\x00\x01\x00\x00abcd", publish_time=0)
        writer.finish()
    code, _, err = run(capsys, "play", str(path))
    one_line(code, err, str(path), "/foo", "no schema", "--exclude-topics /foo")


def test_a_set_value_that_is_not_yaml_is_one_line(
    drive_bag: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(capsys, "identify", str(drive_bag), "--set", "window_s=[")
    one_line(code, err, "--set window_s=[")


@pytest.mark.parametrize("figure", ["modes", "wind", "simulate"])
def test_a_plot_format_other_than_png_is_refused_first(
    figure: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x.weird"
    code, _, err = run(capsys, "plot", figure, "--out", str(out))
    one_line(code, err, str(out), ".png")
    assert not out.exists()


def _full_disk(monkeypatch: pytest.MonkeyPatch, after: int) -> None:
    """Make the bag writer's ``after``-th write fail as a full file system does."""
    original = BagWriter.write
    calls = {"n": 0}

    def write(self: BagWriter, *args: Any, **kwargs: Any) -> None:
        calls["n"] += 1
        if calls["n"] > after:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        original(self, *args, **kwargs)

    monkeypatch.setattr(BagWriter, "write", write)


@pytest.mark.parametrize("action", ["reindex", "canonical"])
def test_a_full_disk_while_writing_a_bag_is_one_line_and_leaves_no_bag(
    action: str,
    drive_bag: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    _full_disk(monkeypatch, after=100)
    out = tmp_path / "copy"
    before = sorted((p.name, p.read_bytes()) for p in drive_bag.iterdir())
    code, _, err = run(capsys, "bag", action, str(drive_bag), "-o", str(out))
    one_line(code, err, str(out), "No space left on device")
    assert not out.exists()
    assert sorted((p.name, p.read_bytes()) for p in drive_bag.iterdir()) == before


def test_reindex_into_a_really_full_file_system(
    tiny_disk: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "bag"
    write_drive_bag(bag)
    size = next(bag.glob("*.mcap")).stat().st_size
    filler = tiny_disk / "filler"
    with filler.open("wb") as stream:  # leave a third of the bag's size free
        stream.write(bytes(shutil.disk_usage(tiny_disk).free - size // 3))
    out = tiny_disk / "copy"
    code, _, err = run(capsys, "bag", "reindex", str(bag), "-o", str(out))
    one_line(code, err, str(out), "No space left on device")
    assert list(tiny_disk.iterdir()) == [filler]


# ---- item 7: scientific notation ----------------------------------------------------------


def test_set_accepts_every_number_python_reads(
    drive_bag: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    settings = [f"{key}={float(value):e}" for key, value in ESTIMATOR.items()]
    argv = [arg for item in settings for arg in ("--set", item)]
    code, out, err = run(capsys, "identify", str(drive_bag), *argv, "--set", "hop_s=5e-1")
    assert code == 0, err
    code, out, err = run(
        capsys, "identify", str(drive_bag), *argv, "--set", "window_s=1e9", "--json"
    )
    assert code == 0, err
    assert json.loads(out)["config"]["window_s"] == 1e9
    for text, fragment in (("nan", "not a finite number"), ("-1e3", "must be > 0.0")):
        code, _, err = run(capsys, "identify", str(drive_bag), "--set", f"window_s={text}")
        one_line(code, err, "window_s", fragment)


def test_scientific_notation_in_yaml_scenarios_and_mappings(tmp_path: Path) -> None:
    path = scenario_file(tmp_path, "solver:\n  dt_s: 5e-3\n  duration_s: 1E1\n", "s.yaml")
    loaded = scenario_module.load(path)
    assert (loaded.solver.dt_s, loaded.solver.duration_s) == (0.005, 10.0)
    config = from_mapping(EstimatorConfig, {"hop_s": "5e-1", "window_s": " 1_0.5 "})
    assert (config.hop_s, config.window_s) == (0.5, 10.5)
    with pytest.raises(ConfigError, match="hop_s: expected a number, got 'soon'"):
        from_mapping(EstimatorConfig, {"hop_s": "soon"})
    with pytest.raises(ConfigError, match=r"dt_s = 1\.0 s must be <= 0\.1"):
        scenario_module.load(scenario_file(tmp_path, "solver:\n  dt_s: 1e0\n", "t.yaml"))


# ---- item 9: the smaller ones -------------------------------------------------------------


def test_an_empty_preset_name_is_not_kph(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "modes", "--preset", "")
    one_line(code, err, "unknown preset ''")


@pytest.mark.parametrize("command", ["simulate", "launch", "modes"])
def test_the_seed_range_is_checked_once_for_every_command(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(capsys, command, "--seed", str(2**64))
    one_line(code, err, f"--seed {2**64}", str(2**63 - 1))


def test_a_scenario_seed_beyond_int64_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(capsys, "modes", "--scenario", scenario_file(tmp_path, f"seed = {2**63}\n"))
    one_line(code, err, "seed", "<=")


@pytest.mark.parametrize(
    ("options", "fragment"),
    [
        (["--duration", "nan"], "--duration nan"),
        (["--rate", "inf"], "--rate inf"),
        (["--start-offset", "1e9"], "past the end"),
    ],
)
def test_play_refuses_what_would_play_nothing(
    options: list[str], fragment: str, drive_bag: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(capsys, "play", str(drive_bag), *options)
    one_line(code, err, fragment)


def test_plot_into_a_directory_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(capsys, "plot", "modes", "--out", str(tmp_path))
    one_line(code, err, str(tmp_path), "is a directory")
    assert not tmp_path.with_suffix(".png").exists()


#: A small, quick wind field for the commands' file handling (4 stations, single-indexed).
SMALL_WIND = '[wind]\nn_points = 4\nfrequency_indexing = "single"\n'


def test_wind_and_simulate_never_overwrite_without_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    field = tmp_path / "field.npz"
    field.write_bytes(b"keep")
    code, _, err = run(capsys, "wind", "--out", str(field))
    one_line(code, err, str(field), "exists already", "--force")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "vehicle.npz").write_bytes(b"keep")
    code, _, err = run(capsys, "simulate", "--out", str(tmp_path / "run"))
    one_line(code, err, "vehicle.npz", "exists already", "--force")
    assert field.read_bytes() == b"keep" == (tmp_path / "run" / "vehicle.npz").read_bytes()
    small = scenario_file(tmp_path, SMALL_WIND)
    code, _, err = run(
        capsys, "wind", "--scenario", small, "--duration", "200", "--out", str(field), "--force"
    )
    assert code == 0, err
    assert set(np.load(field)) >= {"t_s", "u_mps", "w_mps"}


def test_a_full_disk_leaves_no_partial_npz(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def savez(stream: Any, **arrays: Any) -> None:
        stream.write(b"PK\x03\x04 half a zip")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    small = Path(scenario_file(tmp_path, SMALL_WIND))
    monkeypatch.setattr(np, "savez", savez)
    out = tmp_path / "out"
    out.mkdir()
    field = out / "field.npz"
    argv = ["wind", "--scenario", str(small), "--duration", "200", "--out", str(field)]
    code, _, err = run(capsys, *argv, "--quiet")
    one_line(code, err, str(field), "No space left on device")
    assert list(out.iterdir()) == []


def test_a_lane_off_the_deck_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for section in ("test_car", "traffic"):
        path = scenario_file(tmp_path, f"[{section}]\nlane_offset_m = 500.0\n")
        code, _, err = run(capsys, "modes", "--scenario", path)
        one_line(code, err, f"{section}.lane_offset_m = 500.0", "off the deck", "17.25")
    calm = scenario_file(tmp_path, "[traffic]\nenabled = false\nlane_offset_m = 500.0\n")
    assert scenario_module.load(calm).traffic.lane_offset_m == 500.0  # no traffic: no lane


def _cut_with_zero_tail(path: Path, zeros: int) -> Path:
    """The bag's file cut at the end of a chunk near 70 % of it (its summary lost), followed
    by ``zeros`` zero bytes (a lost tail): the zeros begin where a record would, as when the
    last flush ended between records. The chunk is one whose last byte is not zero, so that
    the reader cannot take it for part of the tail (and stop before the zeros)."""
    file = next(path.glob("*.mcap"))
    (path / "metadata.yaml").unlink()
    data = file.read_bytes()
    with file.open("rb") as stream:
        chunks = SeekingReader(stream).get_summary().chunk_indexes  # type: ignore[union-attr]
    ends = [c.chunk_start_offset + c.chunk_length for c in chunks[:-1]]
    ends = [end for end in ends if data[end - 1] != 0]
    assert ends, "no chunk of the bag ends in a byte other than zero"
    cut = min(ends, key=lambda end: abs(end - 0.7 * len(data)))
    file.write_bytes(data[:cut] + bytes(zeros))
    return path


class _CountingStreamReader(StreamReader):
    """mcap's stream reader, counting the reads that it makes of its stream (in ``reads``)."""

    reads: ClassVar[list[int]] = []

    def __init__(self, stream: BinaryIO, *args: Any, **kwargs: Any) -> None:
        type(self).reads.append(0)
        super().__init__(cast(BinaryIO, _CountedReads(stream, type(self).reads)), *args, **kwargs)


class _CountedReads:
    """``stream``, each of its reads counted in the last item of ``reads``."""

    def __init__(self, stream: BinaryIO, reads: list[int]) -> None:
        self._stream, self._reads = stream, reads

    def read(self, size: int = -1) -> bytes:
        self._reads[-1] += 1
        return self._stream.read(size)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def test_a_zero_filled_tail_is_salvaged_at_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The mcap stream reader took each zero byte for a record of opcode 0 (nine bytes a
    record, about 0.5 s per MB): the salvage of a bag with an 8 MB zero-filled tail makes as
    many reads of the file as that of the same bag cut without one (counted, not timed)."""
    plain = tmp_path / "plain"
    write_drive_bag(plain)
    zeroed = tmp_path / "zeroed"
    shutil.copytree(plain, zeroed)
    (zeroed / f"{plain.name}_0.mcap").rename(zeroed / f"{zeroed.name}_0.mcap")
    _cut_with_zero_tail(plain, 0)
    _cut_with_zero_tail(zeroed, 8 * 1024 * 1024)
    monkeypatch.setattr(reader_module, "StreamReader", _CountingStreamReader)
    reader = BagReader(zeroed)
    expected = BagReader(plain)
    zeroed_reads, plain_reads = _CountingStreamReader.reads[-2:]
    assert reader.message_count == expected.message_count > 0
    assert [m.data for m in reader.messages()] == [m.data for m in expected.messages()]
    # Each zero byte read as a record would be some two million reads more.
    assert 0 < zeroed_reads <= plain_reads + 10


def test_the_cli_channel_choices_are_the_estimators() -> None:
    from vbi_ros.cli.identify import CHANNELS

    assert tuple(CHANNEL_AXIS) == CHANNELS


# ---- issue #21: an instant CLI ------------------------------------------------------------

#: Modules that building the parser must not import (a heavy top-level import would).
HEAVY = (
    "numpy",
    "scipy",
    "matplotlib",
    "rclpy",
    "mcap",
    "rosbags",
    "vbi_interfaces",
    "sim_core.scenario",
    "sim_core.bridges",
    "sim_core.vbi",
    "sim_core.wind",
    "sim_core.identify",
)


def test_building_the_parser_imports_nothing_heavy() -> None:
    code = (
        "import sys, json; import vbi_ros.cli.main as m; m.build_parser(); "
        "print(json.dumps(sorted(sys.modules)))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    loaded = set(json.loads(done.stdout))
    heavy = sorted(m for m in loaded if any(m == h or m.startswith(h + ".") for h in HEAVY))
    assert heavy == [], heavy


def test_info_without_scenario_options_loads_no_physics(tmp_path: Path) -> None:
    bag = tmp_path / f"bag-{uuid.uuid4().hex[:6]}"
    write_drive_bag(bag, duration_s=1.0)
    code = (
        "import sys, json; from vbi_ros.cli.main import main; "
        f"rc = main(['info', {str(bag)!r}]); "
        "print(json.dumps([rc, sorted(sys.modules)]))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    rc, loaded = json.loads(done.stdout.strip().splitlines()[-1])
    assert rc == 0
    physics = sorted(m for m in loaded if m.split(".")[0] in ("scipy", "matplotlib", "rclpy"))
    assert physics == [] and "sim_core.scenario" not in loaded, physics
