"""``vbi launch --foxglove``: the live graph over the Foxglove WebSocket protocol.

A client speaking the protocol (tornado's WebSocket client with the SDK's subprotocol, the
JSON control messages and the binary message frames of the Foxglove WebSocket spec) connects
to the server on 127.0.0.1, checks that the IMU, ``/tf`` and ``/bridge/markers`` are advertised
with ros2msg schemas and CDR, subscribes to them, and decodes what arrives with a decoder built
from the advertised schema text alone (``mcap_ros2``'s, as Foxglove builds its own from the
schema), not from the installed message classes.
"""

from __future__ import annotations

import asyncio
import json
import re
import struct
from collections.abc import Callable
from typing import Any

import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from vbi_ros import names

from tests.ros.conftest import Watched

pytestmark = pytest.mark.ros

#: The subprotocol of the foxglove-sdk server (the Foxglove app offers it).
SUBPROTOCOL = "foxglove.sdk.v1"
#: Binary opcode of a message data frame (Foxglove WebSocket protocol).
MESSAGE_DATA = 0x01
WANTED = {
    names.IMU: "sensor_msgs/msg/Imu",
    names.TF: "tf2_msgs/msg/TFMessage",
    names.BRIDGE_MARKERS: "visualization_msgs/msg/MarkerArray",
}
IMU_MESSAGES = 100


async def watch(port: int, timeout_s: float = 120.0) -> tuple[dict[str, Any], dict[str, list]]:
    """Connect, wait for the WANTED channels, subscribe to them, and decode messages until
    there are IMU_MESSAGES IMU messages and at least one of each other topic.

    Returns the advertised channels by topic and the decoded messages by topic.
    """
    from tornado.websocket import websocket_connect

    ws = await websocket_connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL])
    assert ws.selected_subprotocol == SUBPROTOCOL
    channels: dict[str, Any] = {}
    decoders: dict[int, tuple[str, Callable[[bytes], Any]]] = {}
    received: dict[str, list] = {topic: [] for topic in WANTED}
    factory = DecoderFactory()

    def done() -> bool:
        counts = {topic: len(msgs) for topic, msgs in received.items()}
        return counts[names.IMU] >= IMU_MESSAGES and min(counts.values()) >= 1

    try:
        async with asyncio.timeout(timeout_s):
            while not done():
                frame = await ws.read_message()
                assert frame is not None, "the server closed the connection"
                if isinstance(frame, bytes):
                    assert frame[0] == MESSAGE_DATA
                    subscription, _log_time = struct.unpack_from("<IQ", frame, 1)
                    topic, decode = decoders[subscription]
                    received[topic].append(decode(frame[13:]))
                    continue
                data = json.loads(frame)
                if data["op"] != "advertise":
                    continue
                for channel in data["channels"]:
                    if channel["topic"] not in WANTED or channel["topic"] in channels:
                        continue
                    channels[channel["topic"]] = channel
                    sub_id = len(decoders) + 1
                    schema = Schema(
                        id=channel["id"],
                        name=channel["schemaName"],
                        encoding=channel["schemaEncoding"],
                        data=channel["schema"].encode("utf-8"),
                    )
                    decode = factory.decoder_for(channel["encoding"], schema)
                    assert decode is not None, channel["topic"]
                    decoders[sub_id] = (channel["topic"], decode)
                    await ws.write_message(
                        json.dumps(
                            {
                                "op": "subscribe",
                                "subscriptions": [{"id": sub_id, "channelId": channel["id"]}],
                            }
                        )
                    )
    finally:
        ws.close()
    return channels, received


def test_the_live_graph_is_served_to_foxglove(spawn: Callable[[list[str]], Watched]) -> None:
    launch = spawn(
        [
            "-m",
            "vbi_ros.cli.main",
            "launch",
            "--preset",
            "kph",
            "--nodes",
            "wind,simulator,foxglove",
            "--real-time-factor",
            "1",
            "--duration",
            "60",
            "--foxglove-port",
            "0",
        ]
    )
    line = launch.wait_for(lambda text: "Foxglove WebSocket server on ws://" in text, "the server")
    match = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
    assert match is not None, line
    channels, received = asyncio.run(watch(int(match.group(1))))

    for topic, msgtype in WANTED.items():
        channel = channels[topic]
        assert (channel["encoding"], channel["schemaEncoding"]) == ("cdr", "ros2msg"), channel
        assert channel["schemaName"] == msgtype
        # The full definition: the type's own text, then each dependency after a separator.
        assert "\nMSG: std_msgs/Header\n" in channel["schema"]
    imu = received[names.IMU]
    assert len(imu) >= IMU_MESSAGES
    assert {m.header.frame_id for m in imu} == {names.IMU_FRAME}
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in imu]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    # At rest or rolling on the deck: the vertical specific force is about g.
    assert all(abs(m.linear_acceleration.z - 9.81) < 2.0 for m in imu)
    chain = [(t.header.frame_id, t.child_frame_id) for t in received[names.TF][0].transforms]
    assert chain == [(names.MAP_FRAME, names.ODOM_FRAME), (names.ODOM_FRAME, names.BASE_FRAME)]
    namespaces = {m.ns for m in received[names.BRIDGE_MARKERS][0].markers}
    assert {"deck", "pylon", "stays", "deck_deflected", "traffic"} <= namespaces

    assert launch.stop() == 130  # the launcher's status when stopped by SIGINT
    assert "Traceback" not in "\n".join(launch.lines)
    assert re.search(r"\[foxglove\].*(Error|error)", "\n".join(launch.lines)) is None
