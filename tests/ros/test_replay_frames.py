"""``vbi play`` republishes ``/tf`` and ``/tf_static`` (a latched topic), also from an offset
past the static frames: a subscriber fed by the player gets the bag's bytes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from vbi_ros import names
from vbi_ros.bag import BagReader

from tests.conftest import REPO
from tests.ros.test_player import Spawn, drive_bag, play  # noqa: F401 (a fixture)

pytestmark = pytest.mark.ros

#: The committed sample bag (``make bag``): a recorded graph, /tf and /tf_static included.
SAMPLE = REPO / "bags" / "kph_72kmh_crosswind"
NS_PER_S = 1_000_000_000


def test_a_replay_from_an_offset_first_publishes_the_static_frames(
    ros_env: dict[str, str],
    drive_bag: Path,  # noqa: F811 (the fixture imported above)
) -> None:
    result = play(
        ros_env,
        str(drive_bag),
        "--rate",
        "50",
        "--topics",
        names.ODOMETRY,
        names.TF_STATIC,
        "--start-offset",
        "1",
        "--duration",
        "0.5",
    )
    # /tf_static, logged at 0 s, is published before the window's 50 odometry messages.
    assert result["published"] == {names.TF_STATIC: 1, names.ODOMETRY: 50}
    assert result["skipped"] == {}


#: A subscriber of /tf and /tf_static that prints each message's raw CDR bytes (hex), so that
#: the test sees what arrives (the recorder writes its own /tf_static, not the graph's).
LISTENER = """
import sys
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

rclpy.init()
node = rclpy.create_node("frames_listener")
profiles = {
    "/tf": QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE),
    "/tf_static": QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    ),
}
for topic, profile in profiles.items():
    node.create_subscription(
        TFMessage,
        topic,
        lambda data, t=topic: print(t, bytes(data).hex(), flush=True),
        profile,
        raw=True,
    )
print("listening", flush=True)
try:
    rclpy.spin(node)
except BaseException:
    pass
"""


def test_a_subscriber_fed_by_play_gets_the_bag_s_tf_and_tf_static(spawn: Spawn) -> None:
    """What a subscriber receives, not what the player says it sent: from a replay of the
    sample bag that starts 5 s in, the bag's /tf_static (logged at 0 s, before the window) and
    every /tf of the window, byte for byte and in order."""
    source = BagReader(SAMPLE)
    start_ns = (source.start_ns or 0) + 5 * NS_PER_S
    static = [m.data for m in source.messages(topics=[names.TF_STATIC])]
    assert len(static) == 1
    tf = [
        m.data
        for m in source.messages(topics=[names.TF], start_ns=start_ns, end_ns=start_ns + NS_PER_S)
    ]
    assert len(tf) == 50  # /tf at the odometry's 50 Hz

    listener = spawn(["-c", LISTENER])
    listener.wait_for(lambda line: line == "listening", "the listener")
    player = spawn(
        [
            "-m",
            "vbi_ros.cli.main",
            "play",
            str(SAMPLE),
            "--topics",
            names.TF,
            names.TF_STATIC,
            "--start-offset",
            "5",
            "--duration",
            "1",
            "--rate",
            "5",
            "--wait-for",
            names.TF,
            names.TF_STATIC,
            "--json",
            "--quiet",
        ]
    )
    assert player.exit_code("vbi play") == 0
    result = json.loads(next(line for line in player.lines if line.startswith("{")))
    assert result["published"] == {names.TF: len(tf), names.TF_STATIC: 1}

    def received(topic: str) -> list[bytes]:
        return [
            bytes.fromhex(line.split()[1])
            for line in listener.lines
            if line.startswith(f"{topic} ")
        ]

    listener.wait_for(lambda _line: len(received(names.TF)) >= len(tf), "every /tf")
    listener.stop()
    assert received(names.TF_STATIC) == static
    assert received(names.TF) == tf
