"""The recorder node, as a real process: lossless counts, clean close on SIGINT and SIGTERM,
and a bag that a SIGKILL cut short is made whole by ``reindex``."""

from __future__ import annotations

import json
import re
import signal
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from vbi_ros import names
from vbi_ros.bag import BagReader, reindex
from vbi_ros.bag.writer import METADATA_FILE

from tests.conftest import REPO
from tests.ros.conftest import Watched, mcap_counts, reader_counts, rosbags_counts
from tests.test_cli import VBI

pytestmark = pytest.mark.ros

STEPS = 600
STREAMS = (names.CLOCK, names.IMU, names.ODOMETRY)


def counts_in(line: str) -> dict[str, int]:
    """``{topic: n}`` of a recorder status line ``recorded N messages: /a 1, /b 2``."""
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"(/[\w/]+) (\d+)", line)}


def recorded_all(line: str) -> bool:
    counts = counts_in(line) if "recorded" in line else {}
    return all(counts.get(topic) == STEPS for topic in STREAMS)


def record(spawn: Callable[[list[str]], Watched], bag: Path) -> tuple[Watched, Watched]:
    """Start the recorder and the counting publisher; return once all was recorded."""
    recorder = spawn(
        [
            "-m",
            "vbi_ros.nodes.recorder_node",
            "--ros-args",
            "-p",
            f"output:={bag}",
            "-p",
            "status_period_s:=0.1",
            "-p",
            "flush_period_s:=0.1",
        ]
    )
    publisher = spawn(
        ["-m", "tests.ros.fake_nodes.publisher", "--steps", str(STEPS), "--rate-hz", "600"]
    )
    publisher.wait_for(lambda line: line == f"published {STEPS}", "the publisher finish")
    recorder.wait_for(recorded_all, f"{STEPS} messages on each stream in the recorder")
    return recorder, publisher


def info_counts(bag: Path) -> dict[str, int]:
    """Messages per topic as the ``vbi info --json`` command reports them."""
    info = subprocess.run(
        [VBI, "info", str(bag), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
        cwd=REPO,
    )
    return {t["name"]: t["count"] for t in json.loads(info.stdout)["topics"]}


def assert_readable_everywhere(bag: Path, expected: dict[str, int]) -> None:
    with AnyReader([bag]) as reader:
        seen: dict[str, int] = {}
        for connection, _t, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            seen[connection.topic] = seen.get(connection.topic, 0) + 1
    assert seen == expected
    mcap = next(bag.glob("*.mcap"))
    with mcap.open("rb") as stream:
        decoded = sum(
            1
            for *_rest, msg in make_reader(
                stream, decoder_factories=[DecoderFactory()]
            ).iter_decoded_messages()
            if msg is not None
        )
    assert decoded == sum(expected.values())


EXPECTED = {
    **dict.fromkeys(STREAMS, STEPS),
    names.BRIDGE_MODES: 1,
    names.TF_STATIC: 1,
}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_counts_in_the_bag_equal_counts_published(
    spawn: Callable[[list[str]], Watched], tmp_path: Path, sig: signal.Signals
) -> None:
    bag = tmp_path / "run"
    recorder, publisher = record(spawn, bag)
    assert recorder.stop(sig) == 0, "\n".join(recorder.lines[-40:])
    publisher.stop()
    assert (bag / METADATA_FILE).is_file()
    reader = BagReader(bag)
    assert reader.complete and not reader.warnings
    assert {name: t.count for name, t in reader.topics.items()} == EXPECTED
    assert reader.topics[names.IMU].offered_qos[0].reliability == "reliable"
    assert reader.topics[names.BRIDGE_MODES].offered_qos[0].durability == "transient_local"
    # Log time is the receive time under /clock: the bag spans the published sim time.
    assert reader.end_ns is not None and reader.end_ns <= (STEPS - 1) * 10_000_000
    assert_readable_everywhere(bag, EXPECTED)


def test_a_killed_recorder_leaves_a_bag_that_reindex_recovers(
    spawn: Callable[[list[str]], Watched], tmp_path: Path
) -> None:
    bag = tmp_path / "killed"
    recorder, publisher = record(spawn, bag)
    recorder.proc.kill()  # the point of the test: no chance to close the bag
    recorder.stop()
    publisher.stop()
    assert not (bag / METADATA_FILE).exists()
    damaged = BagReader(bag)
    assert not damaged.complete
    result = reindex(bag)
    # The status line came after a flush that held every message.
    assert result.counts == EXPECTED
    assert_readable_everywhere(result.output, EXPECTED)


# A second IMU publisher with other QoS than the first's (transient local, depth 7: still
# matched by the recorder's reliable, volatile subscription), started once the recorder has
# registered the topic and once the recorder has seen it (the file argv[1] exists); it
# publishes LATE_STEPS samples, then idles until SIGINT.
LATE_STEPS = 200
LATE_PUBLISHER = f"""
import os
import sys
import time
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from vbi_ros import conversions, names

LATE_STEPS = {LATE_STEPS}

rclpy.init()
node = rclpy.create_node("late_imu")
profile = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=7,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
pub = node.create_publisher(conversions.Imu, names.IMU, profile)
try:
    # Matched by the recorder's reader, and the recorder has seen this writer (the go file):
    # a volatile reader takes no sample sent before it matched the writer on its side.
    while pub.get_subscription_count() < 1 or not os.path.exists(sys.argv[1]):
        rclpy.spin_once(node, timeout_sec=0.05)
    for i in range(LATE_STEPS):
        msg = conversions.imu_message(
            i, (0.0, 0.0, 9.81), (0.0, 0.0, 0.0), accel_variance_m2ps4=1e-4,
            gyro_variance_r2ps2=1e-6,
        )
        pub.publish(msg)
        time.sleep(0.002)
    print(f"published {{LATE_STEPS}}", flush=True)
    while rclpy.ok():
        rclpy.spin_once(node, timeout_sec=0.1)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
"""


def test_a_late_publisher_with_other_qos_leaves_the_registered_qos_and_every_count(
    spawn: Callable[[list[str]], Watched], tmp_path: Path
) -> None:
    """As rosbag2's recorder, the offered QoS of a topic are those of its registration: a
    publisher that joins later with other QoS changes neither metadata.yaml's list nor the
    MCAP channel's, and rosbags (which pairs the two), the mcap library and ``vbi info`` all
    count every message of both publishers (rosbags read none of a topic whose lists
    differed)."""
    bag = tmp_path / "late"
    recorder, first = record(spawn, bag)
    go = tmp_path / "go"
    late = spawn(["-c", LATE_PUBLISHER, str(go)])
    recorder.wait_for(
        lambda line: f"{names.IMU} has 2 publishers" in line, "the recorder meet the late one"
    )
    go.touch()
    late.wait_for(lambda line: line == f"published {LATE_STEPS}", "the late publisher finish")
    recorder.wait_for(
        lambda line: counts_in(line).get(names.IMU) == STEPS + LATE_STEPS,
        "both publishers' IMU samples recorded",
    )
    assert recorder.stop() == 0, "\n".join(recorder.lines[-40:])
    late.stop()
    first.stop()
    metadata = yaml.safe_load((bag / METADATA_FILE).read_text())["rosbag2_bagfile_information"]
    (imu,) = [
        t["topic_metadata"]
        for t in metadata["topics_with_message_count"]
        if t["topic_metadata"]["name"] == names.IMU
    ]
    in_yaml = imu["offered_qos_profiles"]
    mcap = next(bag.glob("*.mcap"))
    with mcap.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    (channel,) = [c for c in summary.channels.values() if c.topic == names.IMU]
    in_channel = yaml.safe_load(channel.metadata["offered_qos_profiles"])
    # The registration's one profile (the first publisher's), in both places.
    assert in_yaml == in_channel and len(in_yaml) == 1
    assert (in_yaml[0]["reliability"], in_yaml[0]["durability"]) == ("reliable", "volatile")
    in_info = info_counts(bag)
    assert in_info == {**EXPECTED, names.IMU: STEPS + LATE_STEPS}
    assert rosbags_counts(bag) == mcap_counts(bag) == reader_counts(bag) == in_info


@pytest.mark.slow  # about 15 s: the graph's start-up, then 3 s of sim time
def test_launch_records_a_split_compressed_filtered_bag(
    spawn: Callable[[list[str]], Watched], tmp_path: Path
) -> None:
    """``vbi launch --record`` with rosbag2's split, compression and exclude options: every
    reader (rosbags, the mcap library, ``vbi info``) counts the same messages per topic on
    the split bag, without the excluded ones. With an estimator beside the simulator,
    ``/diagnostics`` has a second publisher that the recorder meets after registering the
    topic (rosbags once read none of its messages)."""
    bag = tmp_path / "live"
    excluded = [names.WIND_FIELD_CLOUD, names.TF_STATIC]
    launch = spawn(
        [
            *("-m", "vbi_ros.cli.main", "launch", "--preset", "yang2004"),
            *("--real-time-factor", "0", "--duration", "3"),
            *("--nodes", "wind,simulator,estimator_vertical"),
            *("--record", str(bag), "--max-bag-duration", "1", "--compression", "lz4"),
            *("--exclude-topics", *excluded),
        ]
    )
    # vbi launch ends by itself once the simulator is done: a SIGINT here would race its
    # last words (and make it exit 130, "interrupted").
    assert launch.exit_code("vbi launch") == 0, "\n".join(launch.lines[-40:])
    # 3 s of sim time split at 1 s of log time: three files, or two when the recorder's clock
    # (its log time) lags the last messages on a loaded machine.
    files = sorted(bag.glob("*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))
    assert [p.name for p in files] == [f"live_{i}.mcap" for i in range(len(files))]
    assert len(files) >= 2
    counts = reader_counts(bag)
    assert counts == info_counts(bag)
    # The estimator's topics are registered with no message in 3 s: those readers count
    # only the messages they find.
    assert rosbags_counts(bag) == mcap_counts(bag) == {t: n for t, n in counts.items() if n}
    assert counts[names.CLOCK] == counts[names.IMU] == 601  # 3 s at 200 Hz, both ends
    publishers = json.loads(BagReader(bag).metadata["custom_data"]["publishers"])
    # Two publishers (a node's name may still be unknown when its endpoint is discovered).
    assert len(publishers[names.DIAGNOSTICS]) == 2
    assert counts[names.DIAGNOSTICS] >= 2
    assert not set(excluded) & set(counts)
    reader = BagReader(bag)
    assert reader.complete and reader.compression == "lz4" and not reader.warnings
