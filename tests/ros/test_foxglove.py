"""``vbi launch --foxglove`` and ``vbi play --foxglove``: the graph over the Foxglove WebSocket
protocol, and the layout and bag that Foxglove opens.

A client speaking the protocol (tornado's WebSocket client with the SDK's subprotocol, the
JSON control messages and the binary message frames of the Foxglove WebSocket spec) connects
to the server on 127.0.0.1, checks that the IMU, ``/tf``, ``/tf_static`` and ``/bridge/markers``
are advertised with ros2msg schemas and CDR, subscribes to them, and decodes what arrives with
a decoder built from the advertised schema text alone (``mcap_ros2``'s, as Foxglove builds its
own from the schema), not from the installed message classes: for the live graph (by
``--foxglove-port`` and by a launch file's ``foxglove`` node) and for a replay of the sample
bag. Also: a replay's port in use, the layout's topics and message paths, and Foxglove's own
decoding libraries on the sample bag.
"""

from __future__ import annotations

import asyncio
import json
import re
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from vbi_ros import names
from vbi_ros.bag import BagReader
from vbi_ros.bag.frames import sensor_transforms

from sim_core import scenario as scenario_module
from tests.conftest import REPO
from tests.ros.conftest import Watched
from tests.ros.test_tf import check_foxglove_s_libraries_read_what_mcap_ros2_reads, js_libraries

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
STATIC_TYPE = "tf2_msgs/msg/TFMessage"
IMU_MESSAGES = 100
#: The server's status when a subscription names a channel it has not (yet) advertised.
UNKNOWN_CHANNEL = re.compile(r"Unknown channel ID: (\d+)")
#: Most status messages a watch takes before it fails (each refusal is one).
MAX_STATUSES = 20
#: The committed sample bag (``make bag``), for a replay.
SAMPLE = REPO / "bags" / "kph_72kmh_crosswind"


async def watch(
    port: int, wanted: dict[str, str] = WANTED, timeout_s: float = 120.0
) -> tuple[dict[str, Any], dict[str, list]]:
    """Connect, wait for the ``wanted`` channels, subscribe to them, and decode messages until
    there are IMU_MESSAGES IMU messages and at least one of each other topic.

    A subscription answered by the status "Unknown channel ID: N" is sent again: foxglove-sdk
    (0.30, and its main branch in August 2026: ``ConnectedClient::advertise_channels``) queues
    the advertisement before it records the channel as advertised to the client, so a client
    that subscribes at once can be refused while the server's thread is descheduled between
    the two (seen in two full runs of the suite). Returns the advertised channels by topic and the
    decoded messages by topic.
    """
    from tornado.websocket import websocket_connect

    ws = await websocket_connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL])
    assert ws.selected_subprotocol == SUBPROTOCOL
    channels: dict[str, Any] = {}
    decoders: dict[int, tuple[str, Callable[[bytes], Any]]] = {}
    received: dict[str, list] = {topic: [] for topic in wanted}
    factory = DecoderFactory()
    #: Each subscription's request by channel id, to send again if refused as unknown.
    requests: dict[int, str] = {}
    statuses: list[str] = []

    def done() -> bool:
        counts = {topic: len(msgs) for topic, msgs in received.items()}
        return counts[names.IMU] >= IMU_MESSAGES and min(counts.values()) >= 1

    try:
        async with asyncio.timeout(timeout_s):
            while not done():
                frame = await ws.read_message()
                assert frame is not None, (
                    f"the server closed the connection; its status messages: {statuses}"
                )
                if isinstance(frame, bytes):
                    assert frame[0] == MESSAGE_DATA
                    subscription, _log_time = struct.unpack_from("<IQ", frame, 1)
                    topic, decode = decoders[subscription]
                    received[topic].append(decode(frame[13:]))
                    continue
                data = json.loads(frame)
                if data["op"] == "status":
                    statuses.append(data["message"])
                    refused = UNKNOWN_CHANNEL.fullmatch(data["message"])
                    if refused is not None and int(refused.group(1)) in requests:
                        assert len(statuses) <= MAX_STATUSES, statuses
                        await asyncio.sleep(0.05)
                        await ws.write_message(requests[int(refused.group(1))])
                    continue
                if data["op"] != "advertise":
                    continue
                for channel in data["channels"]:
                    if channel["topic"] not in wanted or channel["topic"] in channels:
                        continue
                    channels[channel["topic"]] = channel
                    sub_id = len(decoders) + 1
                    schema = Schema(
                        id=channel["id"],
                        name=channel["schemaName"],
                        encoding=channel["schemaEncoding"],
                        data=channel["schema"].encode("utf-8"),
                    )
                    decoder = factory.decoder_for(channel["encoding"], schema)
                    assert decoder is not None, channel["topic"]
                    decoders[sub_id] = (channel["topic"], decoder)
                    requests[channel["id"]] = json.dumps(
                        {
                            "op": "subscribe",
                            "subscriptions": [{"id": sub_id, "channelId": channel["id"]}],
                        }
                    )
                    await ws.write_message(requests[channel["id"]])
    finally:
        ws.close()
    return channels, received


def served_port(process: Watched) -> int:
    """The port that the foxglove node of ``process`` logs that it serves on."""
    line = process.wait_for(
        lambda text: "Foxglove WebSocket server on ws://" in text, "the server"
    )
    match = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
    assert match is not None, line
    return int(match.group(1))


def watch_served(
    process: Watched, wanted: dict[str, str]
) -> tuple[dict[str, Any], dict[str, list]]:
    """:func:`watch` the server that ``process`` logs; a failure quotes the process's last
    lines (why the server went away)."""
    try:
        return asyncio.run(watch(served_port(process), wanted))
    except AssertionError as exc:
        tail = "\n".join(process.lines[-40:])
        raise AssertionError(f"{exc}\nthe served process's last lines:\n{tail}") from None


def check_served(channels: dict[str, Any], received: dict[str, list]) -> None:
    """The channels are advertised with their full ros2msg schemas and CDR, and what came
    decodes to the graph's IMU, car frames and bridge markers."""
    for topic in received:
        channel = channels[topic]
        assert (channel["encoding"], channel["schemaEncoding"]) == ("cdr", "ros2msg"), channel
        assert channel["schemaName"] == WANTED.get(topic, STATIC_TYPE)
        # The full definition: the type's own text, then each dependency after a separator.
        assert "\nMSG: std_msgs/Header\n" in channel["schema"]
    imu = received[names.IMU]
    assert len(imu) >= IMU_MESSAGES
    assert {m.header.frame_id for m in imu} == {names.IMU_FRAME}
    stamps = [stamp_ns(m.header) for m in imu]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    # At rest or rolling on the deck: the vertical specific force is about g.
    assert all(abs(m.linear_acceleration.z - 9.81) < 2.0 for m in imu)
    chain = [(t.header.frame_id, t.child_frame_id) for t in received[names.TF][0].transforms]
    assert chain == [(names.MAP_FRAME, names.ODOM_FRAME), (names.ODOM_FRAME, names.BASE_FRAME)]
    namespaces = {m.ns for m in received[names.BRIDGE_MARKERS][0].markers}
    assert {"deck", "pylon", "stays", "deck_deflected", "traffic"} <= namespaces


def stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)


def frames(msg: Any) -> list[tuple[int, str, str, float, float, float, float]]:
    """A TFMessage's transforms: stamp, parent, child, translation and the rotation's w."""
    return [
        (
            stamp_ns(t.header),
            t.header.frame_id,
            t.child_frame_id,
            t.transform.translation.x,
            t.transform.translation.y,
            t.transform.translation.z,
            t.transform.rotation.w,
        )
        for t in msg.transforms
    ]


#: A launch file of the graph with a ``foxglove`` node (port 0: a free one, logged).
LAUNCH_FILE = """\
launch:
  - node: {pkg: vbi_ros, exec: wind_node, name: wind, output: screen}
  - node: {pkg: vbi_ros, exec: simulator_node, name: simulator, output: screen, on_exit: shutdown}
  - node:
      pkg: vbi_ros
      exec: foxglove_node
      name: foxglove
      output: screen
      param:
        - {name: port, value: 0}
"""


@pytest.mark.parametrize("how", ["--foxglove-port", "launch file"])
def test_the_live_graph_is_served_to_foxglove(
    spawn: Callable[[list[str]], Watched], tmp_path: Path, how: str
) -> None:
    """``vbi launch --foxglove-port 0`` (which implies ``--foxglove``), and a launch file with
    a ``foxglove`` node: the IMU, /tf, /tf_static and /bridge/markers of the live graph."""
    if how == "launch file":
        launch_file = tmp_path / "foxglove.launch.yaml"
        launch_file.write_text(LAUNCH_FILE, encoding="utf-8")
        graph = [str(launch_file)]
    else:
        graph = ["--nodes", "wind,simulator,foxglove", "--foxglove-port", "0"]
    launch = spawn(
        [
            "-m",
            "vbi_ros.cli.main",
            "launch",
            *graph,
            "--preset",
            "kph",
            "--real-time-factor",
            "1",
            "--duration",
            "60",
        ]
    )
    channels, received = watch_served(launch, {**WANTED, names.TF_STATIC: STATIC_TYPE})
    check_served(channels, received)
    # The static frames, latched in the live graph: the client, which subscribed after the
    # simulator published them, gets them at the sensor model's mounts.
    mounts = {
        (t.parent, t.child, t.x_m, t.y_m, t.z_m)
        for t in sensor_transforms(scenario_module.preset("kph"))
    }
    assert {(p, c, x, y, z) for _t, p, c, x, y, z, _w in frames(received[names.TF_STATIC][0])} == (
        mounts
    )

    assert launch.stop() == 130  # the launcher's status when stopped by SIGINT
    assert "Traceback" not in "\n".join(launch.lines)
    assert re.search(r"\[foxglove\].*(Error|error)", "\n".join(launch.lines)) is None


def test_a_replay_is_served_to_foxglove(spawn: Callable[[list[str]], Watched]) -> None:
    """``vbi play BAG --foxglove-port 0`` on the sample bag: the client, which connects after
    the player has published the latched /tf_static, still gets it (the node subscribes to a
    latched topic transient local), and what it decodes is the bag's, message for message."""
    player = spawn(
        ["-m", "vbi_ros.cli.main", "play", str(SAMPLE), "--foxglove-port", "0", "--rate", "2"]
    )
    wanted = {**WANTED, names.TF_STATIC: STATIC_TYPE}
    channels, received = watch_served(player, wanted)
    assert player.stop() == 0
    assert "Traceback" not in "\n".join(player.lines)
    check_served(channels, received)

    reader = BagReader(SAMPLE)
    decode = reader.decoder()
    recorded = {
        topic: [decode(m) for m in reader.messages(topics=[topic])]
        for topic in (names.IMU, names.TF_STATIC)
    }
    (static,) = recorded[names.TF_STATIC]
    assert [frames(m) for m in received[names.TF_STATIC]] == [frames(static)]
    by_stamp = {stamp_ns(m.header): m for m in recorded[names.IMU]}
    for got in received[names.IMU]:
        bag = by_stamp[stamp_ns(got.header)]
        assert (got.linear_acceleration.x, got.linear_acceleration.y) == (
            bag.linear_acceleration.x,
            bag.linear_acceleration.y,
        )
        assert got.angular_velocity.z == bag.angular_velocity.z


# -- the layout (docs/foxglove/vbi_layout.json) -------------------------------------------------

LAYOUT = REPO / "docs" / "foxglove" / "vbi_layout.json"
#: A message path's field: a name, then slices or indices ``[...]`` and filters ``{...}``.
_FIELD = re.compile(r"^(\w+)((?:\[[^\]]*\]|\{[^}]*\})*)$")


def _layout_strings(node: Any) -> list[str]:
    """Every string in the layout, keys and values, at any depth."""
    if isinstance(node, dict):
        return [text for key, value in node.items() for text in [key, *_layout_strings(value)]]
    if isinstance(node, list):
        return [text for value in node for text in _layout_strings(value)]
    return [node] if isinstance(node, str) else []


def _field_type(msgtype: str, path: str) -> str:
    """The ROS type that ``path`` (``a.b[:]{c==2}.d``) reaches in ``msgtype``; fails naming
    the first field that the type does not have."""
    from vbi_ros.nodes.recorder_node import message_class

    current = msgtype
    for part in path.split("."):
        match = _FIELD.match(part)
        assert match is not None, f"{msgtype}: cannot read {part!r} of {path!r}"
        name, suffix = match.groups()
        cls = message_class(current if "/msg/" in current else current.replace("/", "/msg/"))
        assert cls is not None, current
        fields = cls.get_fields_and_field_types()
        assert name in fields, f"{current} has no field {name!r} (path {path!r})"
        kind = fields[name]
        sequence = re.match(r"^sequence<(.+)>$|^(.+)\[\d*\]$", kind)
        if suffix:
            assert sequence is not None, f"{current}.{name} is not an array (path {path!r})"
            kind = sequence.group(1) or sequence.group(2)
            for condition in re.findall(r"\{(\w+)==[^}]+\}", suffix):
                element = message_class(kind.replace("/", "/msg/"))
                assert element is not None and condition in element.get_fields_and_field_types()
        current = kind
    return current


def test_the_layout_is_make_layout_s_and_names_the_graph_s_topics() -> None:
    """The committed layout is what ``make_layout.py`` writes, and every topic it names is a
    topic of the recorded graph (the sample bag), with every message path's fields in the
    topic's type, the wind cloud's colour field among its point fields, and the followed
    frame on /tf."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_layout", LAYOUT.parent / "make_layout.py")
    assert spec is not None and spec.loader is not None
    make_layout = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_layout)
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))
    assert layout == json.loads(make_layout.layout().to_json())

    reader = BagReader(SAMPLE)
    types = {name: topic.msgtype for name, topic in reader.topics.items()}
    named: dict[str, str] = {}
    for value in _layout_strings(layout):
        if not value.startswith("/"):
            continue
        matching = [t for t in types if value == t or value.startswith(t + ".")]
        assert matching, f"the layout names {value!r}, which is no topic of the graph"
        topic = max(matching, key=len)
        named[value] = topic
        if value != topic:
            _field_type(types[topic], value[len(topic) + 1 :])
    assert set(named.values()) == {
        names.BRIDGE_MARKERS,
        names.VEHICLE_MARKERS,
        names.WIND_FIELD_CLOUD,
        names.ODOMETRY,
        names.GNSS_FIX,
        names.IMU,
        names.SPECTRUM,
        names.LATERAL_FREQUENCIES,
        names.BRIDGE_MODES,
    }
    decode = reader.decoder()
    scene = layout["content"]["items"][0]["content"]["config"]
    cloud = decode(next(reader.messages(topics=[names.WIND_FIELD_CLOUD])))
    assert scene["topics"][names.WIND_FIELD_CLOUD]["colorField"] in {f.name for f in cloud.fields}
    tf = decode(next(reader.messages(topics=[names.TF])))
    assert scene["followTf"] in {t.child_frame_id for t in tf.transforms}


def test_a_replay_whose_foxglove_port_is_taken_ends_with_one_line(
    ros_env: dict[str, str],
) -> None:
    """``vbi play --foxglove-port`` on a port in use: status 2 and one line naming it, before
    anything is played (not a replay without the server that was asked for)."""
    import socket
    import subprocess

    from tests.test_cli import VBI

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        done = subprocess.run(
            [VBI, "play", str(SAMPLE), "--duration", "1", "--foxglove-port", str(port)],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
            cwd=REPO,
        )
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    (line,) = [text for text in done.stderr.splitlines() if text.startswith("vbi play:")]
    assert f"127.0.0.1:{port}" in line and "in use" in line, line
    assert "published" not in done.stdout


@js_libraries
def test_foxglove_s_own_libraries_read_the_sample_bag() -> None:
    """The committed sample bag, a recording of the whole graph (the estimator's topics too,
    which a short fresh bag has none of), read by Foxglove's libraries as mcap_ros2 reads it."""
    result = check_foxglove_s_libraries_read_what_mcap_ros2_reads(sorted(SAMPLE.glob("*.mcap")))
    assert {names.LATERAL_FREQUENCIES, names.SPECTRUM, names.BRIDGE_MODES} <= set(result["counts"])
