"""Bags written by vbi_ros.bag read back everywhere: rosbags, mcap + mcap_ros2, our reader."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from vbi_ros import conversions, names
from vbi_ros.bag import BagReader, BagWriter, definitions
from vbi_ros.bag.frames import TF_STATIC_TYPE, StaticTransform, tf_static_cdr
from vbi_ros.bag.qos import QosProfile

SAMPLE_RATE_HZ = 100.0
TONE_HZ = 0.8
VERTICAL_TONE_HZ = 0.45
SPEED_MPS = 20.0
START_X_M = -20.0
# Estimator settings for the short synthetic crossing (deck 0..50 m, 2.5 s on it).
ESTIMATOR = {
    "min_window_s": 1.0,
    "window_s": 2.0,
    "segment_s": 1.0,
    "hop_s": 0.5,
    "bridge_end_m": 50.0,
}
# What the simulator offers for its vehicle streams (qos.SENSOR_PUBLISHER).
SENSOR = QosProfile(history="keep_last", depth=10000, reliability="reliable")
LATCHED = QosProfile(depth=1, durability="transient_local")


def write_drive_bag(path: Path, duration_s: float = 4.5, seed: int = 3) -> dict[str, int]:
    """A synthetic crossing: IMU with a lateral and a vertical tone, odometry, /clock, modes,
    wind, tf.

    Returns the message count per topic.
    """
    rng = np.random.default_rng(seed)
    writer = BagWriter(path, chunk_size_bytes=16 * 1024)
    writer.add_topic(names.CLOCK, "rosgraph_msgs/msg/Clock", offered_qos=[QosProfile()])
    writer.add_topic(names.IMU, "sensor_msgs/msg/Imu", offered_qos=[SENSOR])
    writer.add_topic(names.ODOMETRY, "nav_msgs/msg/Odometry", offered_qos=[SENSOR])
    writer.add_topic(
        names.BRIDGE_MODES, "vbi_interfaces/msg/ModalFrequencies", offered_qos=[LATCHED]
    )
    writer.add_topic(names.WIND_FIELD, "vbi_interfaces/msg/WindField", offered_qos=[QosProfile()])
    writer.add_topic(names.TF_STATIC, TF_STATIC_TYPE, offered_qos=[LATCHED])
    modes = conversions.modal_frequencies_message(
        0, "synthetic", [0.5, TONE_HZ, 1.4], ["vertical", "lateral", "torsional"], [0.02] * 3
    )
    writer.write(names.BRIDGE_MODES, 0, serialize_message(modes))
    transforms = [StaticTransform(names.BASE_FRAME, names.IMU_FRAME, 0.5, 0.0, 0.8)]
    writer.write(names.TF_STATIC, 0, tf_static_cdr(transforms, 0))
    step_ns = round(1e9 / SAMPLE_RATE_HZ)
    for i in range(round(duration_s * SAMPLE_RATE_HZ)):
        t_ns = i * step_ns
        t_s = t_ns / 1e9
        writer.write(names.CLOCK, t_ns, serialize_message(conversions.clock_message(t_ns)))
        lateral = 0.05 * math.sin(2 * math.pi * TONE_HZ * t_s) + 0.005 * rng.normal()
        vertical = 9.81 + 0.05 * math.sin(2 * math.pi * VERTICAL_TONE_HZ * t_s)
        force = (0.0, lateral, vertical)
        imu = conversions.imu_message(
            t_ns, force, (0.0, 0.0, 0.0), accel_variance_m2ps4=1e-4, gyro_variance_r2ps2=1e-6
        )
        writer.write(names.IMU, t_ns, serialize_message(imu))
        odom = Odometry()
        odom.header.stamp = conversions.ns_to_time(t_ns)
        odom.header.frame_id = names.MAP_FRAME
        odom.pose.pose.position.x = START_X_M + SPEED_MPS * t_s
        writer.write(names.ODOMETRY, t_ns, serialize_message(odom))
        if i % 50 == 0:
            x = np.array([0.0, 25.0, 50.0])
            wind = conversions.wind_field_message(
                t_ns,
                x,
                np.zeros(3),
                np.full(3, 30.0),
                rng.normal(size=(3, 3)),
                mean_speed_mps=20.0,
                mean_direction_rad=math.pi / 2,
                reference_height_m=30.0,
            )
            writer.write(names.WIND_FIELD, t_ns, serialize_message(wind))
    writer.close()
    return {name: topic.count for name, topic in writer.topics.items()}


@pytest.fixture(scope="module")
def drive_bag(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, int]]:
    path = tmp_path_factory.mktemp("bags") / "drive"
    return path, write_drive_bag(path)


def test_rosbags_reads_and_decodes_every_message(drive_bag: tuple[Path, dict[str, int]]) -> None:
    path, counts = drive_bag
    seen: dict[str, int] = {}
    with AnyReader([path]) as reader:
        for connection, _t, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            seen[connection.topic] = seen.get(connection.topic, 0) + 1
            if connection.topic == names.TF_STATIC:
                assert msg.transforms[0].child_frame_id == names.IMU_FRAME
            if connection.topic == names.BRIDGE_MODES:
                assert [m.frequency_hz for m in msg.modes] == [0.5, TONE_HZ, 1.4]
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert seen == counts
    assert qos[names.IMU][0].depth == 10000
    assert qos[names.IMU][0].reliability.name == "RELIABLE"
    assert qos[names.BRIDGE_MODES][0].durability.name == "TRANSIENT_LOCAL"


def test_mcap_ros2_decodes_every_message(drive_bag: tuple[Path, dict[str, int]]) -> None:
    path, counts = drive_bag
    with (path / "drive_0.mcap").open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        seen: dict[str, int] = {}
        for _schema, channel, _message, decoded in reader.iter_decoded_messages():
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            if channel.topic == names.IMU:
                assert decoded.header.frame_id == names.IMU_FRAME
        summary = reader.get_summary()
        record = next(m for m in reader.iter_metadata() if m.name == "rosbag2")
    assert seen == counts
    assert summary is not None
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels[names.IMU].metadata) == {"offered_qos_profiles", "topic_type_hash"}
    schema = summary.schemas[channels[names.ODOMETRY].schema_id]
    assert schema.encoding == "ros2msg"
    assert b"MSG: geometry_msgs/PoseWithCovariance" in schema.data
    embedded = yaml.safe_load(record.metadata["serialized_metadata"])
    assert embedded["message_count"] == sum(counts.values())


def test_metadata_yaml_is_version_9_with_counts_and_hashes(
    drive_bag: tuple[Path, dict[str, int]],
) -> None:
    path, counts = drive_bag
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["drive_0.mcap"]
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert {name: t["message_count"] for name, t in topics.items()} == counts
    imu = topics[names.IMU]["topic_metadata"]
    # The standard Jazzy hash of sensor_msgs/msg/Imu, as rclpy and rosbags compute it.
    assert imu["type_description_hash"] == definitions.jazzy_typestore().hash_rihs01(
        "sensor_msgs/msg/Imu"
    )
    assert imu["offered_qos_profiles"][0]["reliability"] == "reliable"


def test_our_reader_gives_counts_rates_and_time_order(
    drive_bag: tuple[Path, dict[str, int]],
) -> None:
    path, counts = drive_bag
    reader = BagReader(path)
    assert reader.complete and not reader.warnings
    assert {name: t.count for name, t in reader.topics.items()} == counts
    assert reader.topics[names.IMU].rate_hz == pytest.approx(SAMPLE_RATE_HZ)
    times = [m.log_time_ns for m in reader.messages()]
    assert times == sorted(times) and len(times) == sum(counts.values())
    decode = reader.decoder()
    first = next(reader.messages(topics=[names.ODOMETRY]))
    assert decode(first).pose.pose.position.x == START_X_M


def test_definitions_carry_every_dependency_once() -> None:
    text = definitions.message_definition("vbi_interfaces/msg/FrequencyEstimate")
    assert text.count("MSG: builtin_interfaces/Time") == 1
    assert "MSG: vbi_interfaces/PeakEstimate" in text
    assert "uint8 STATUS_CONFIRMED = 1" in text


def test_the_bag_package_needs_no_rclpy() -> None:
    code = (
        "import sys, vbi_ros.bag, vbi_ros.bag.identify, vbi_ros.bag.frames; "
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'rclpy'))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
