"""Recorder node: every topic of the graph, raw CDR, into a rosbag2 MCAP bag.

Every ``discovery_period_s`` (wall time) it lists the graph's topics and subscribes, raw
(serialized CDR, nothing decoded), to each new one that has a publisher and matches the
filter, as ``ros2 bag record`` filters: ``topics`` (exact names) and ``regex`` select (both
empty: every topic), then ``exclude_topics`` (exact names) and ``exclude_regex`` remove
(default: ``/rosout`` and ``/parameter_events``). The filter applies to the recorder's own
``/tf_static`` too (recorded when it passes); ``/clock`` is recorded when it passes, and the
log times are sim time either way (the node's clock follows ``/clock`` whether or not it is
recorded). The recording is split into ``<bag>_0.mcap``, ``<bag>_1.mcap``, ... by
``max_bag_size_bytes`` and ``max_bag_duration_s`` (log time, so sim time; 0: no split), and
its chunks are compressed with ``compression`` (``none``, ``lz4``, ``zstd``); see
:mod:`vbi_ros.bag.writer`. It subscribes with the publishers' QoS: reliable only if every
publisher is, transient local only if every publisher is (so latched data such as
``/bridge/modes`` arrives), keep-last ``queue_depth``; the offered QoS recorded for a topic
are those of its registration (a publisher that joins later is not
added: metadata.yaml and the MCAP channel keep one list, as rosbag2's do). Each message is
logged at its receive time under the graph's clock (``use_sim_time``: sim time). With the
first message it writes ``/tf_static`` (``base_link`` -> ``imu_link``, ``gnss_link``,
``anemometer_link``: the simulator's list, see :mod:`vbi_ros.bag.frames`). Chunks are bounded
and flushed every ``flush_period_s`` (wall), so a killed recorder leaves a bag that ``vbi bag
reindex`` recovers; SIGINT and SIGTERM close the bag with its summary and ``metadata.yaml``.
The bag code is
:class:`vbi_ros.bag.writer.BagWriter`; this node only adapts rclpy to it.

A write that fails (the disk is full) ends the node with one line and status 1: the file is
cut back to its last complete chunk (see the writer), and ``vbi bag reindex`` completes it.

Publishers: the topics of ``single_publisher_topics`` (the simulator's and the wind node's
streams, ``/clock``) must have one publisher each. A second one (a ``vbi play`` on the same
domain, a second simulator) is warned about on stderr when discovered, naming every
publisher, and the bag notes it: rclpy does not give a message's publisher (rosbag2's
per-message ``publisher_gid`` comes from rclcpp's message info), so the bag's
``custom_data`` carries ``publishers`` (JSON: per topic, each publisher's GID and node) and
``multiple_publishers`` (the single-publisher topics that had more than one), which
``vbi info`` reports.
"""

from __future__ import annotations

import functools
import importlib
import json
import re
import sys
import time
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from vbi_ros import names
from vbi_ros.bag import qos as bag_qos
from vbi_ros.bag.errors import BagError, BagWriteError
from vbi_ros.bag.frames import TF_STATIC_TYPE, sensor_transforms, tf_static_cdr
from vbi_ros.bag.writer import COMPRESSIONS, MIN_SPLIT_SIZE_BYTES, BagWriter
from vbi_ros.nodes.runner import NodeFailure, queued, run_node, taken, use_sim_time
from vbi_ros.parameters import ParameterError, declare_scenario

DEFAULT_EXCLUDE = r"^/(rosout|parameter_events)$"
#: Topics with one publisher in a graph: the simulator's streams, /clock, the wind node's.
SINGLE_PUBLISHER_TOPICS = (
    names.CLOCK,
    names.IMU,
    names.ODOMETRY,
    names.GNSS_FIX,
    names.VEHICLE_ANEMOMETER,
    names.BRIDGE_MODES,
    names.WIND_FIELD,
    names.WIND_FIELD_CLOUD,
    names.WIND_ANEMOMETER,
)
#: Most messages of one topic taken in one callback (see :meth:`RecorderNode._on_message`).
_BURST = 64


def bag_profile(profile: QoSProfile) -> bag_qos.QosProfile:
    """A discovered rclpy QoS profile in the bag's form."""
    return bag_qos.QosProfile(
        history=profile.history.name.lower(),
        depth=int(profile.depth),
        reliability=profile.reliability.name.lower(),
        durability=profile.durability.name.lower(),
        deadline_ns=int(profile.deadline.nanoseconds),
        lifespan_ns=int(profile.lifespan.nanoseconds),
        liveliness=profile.liveliness.name.lower(),
        liveliness_lease_duration_ns=int(profile.liveliness_lease_duration.nanoseconds),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def subscription_profile(offered: list[QoSProfile], depth: int) -> QoSProfile:
    """The QoS that receives from every offered profile (rosbag2's adaptive choice)."""
    reliable = bool(offered) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def message_class(msgtype: str) -> Any:
    """The rclpy message class of ``pkg/msg/Name`` (None if its package is not installed)."""
    pkg, _, name = msgtype.partition("/msg/")
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError, ValueError):
        return None


def endpoint_identity(info: Any) -> tuple[str, str]:
    """``(GID as hex, fully qualified node name)`` of a discovered endpoint."""
    namespace = str(info.node_namespace).rstrip("/")
    return bytes(info.endpoint_gid).hex(), f"{namespace}/{info.node_name}"


def default_output() -> str:
    """``vbi_bag_YYYYmmdd-HHMMSS`` in the working directory (rosbag2's naming, local time)."""
    return time.strftime("vbi_bag_%Y%m%d-%H%M%S")


class RecorderNode(Node):
    """Subscribes raw to the graph's topics and writes them to one MCAP bag."""

    def __init__(self) -> None:
        super().__init__("recorder")
        use_sim_time(self)
        scenario = declare_scenario(self, ())
        output = self._declare("output", "", "bag directory to create (default: vbi_bag_<date>)")
        self.topic_list: list[str] = list(
            self._declare("topics", Parameter.Type.STRING_ARRAY, "exact topic names (empty: all)")
        )
        self.regex = self._compile("regex", "")
        self.exclude_topics = set(
            self._declare(
                "exclude_topics", Parameter.Type.STRING_ARRAY, "exact topic names not recorded"
            )
        )
        self.exclude = self._compile("exclude_regex", DEFAULT_EXCLUDE)
        self.queue_depth = self._declare(
            "queue_depth", 10000, "subscription history depth (messages)", integer=(1, 100000)
        )
        discovery_s = self._declare(
            "discovery_period_s", 0.2, "topic discovery period (wall) [s]", floating=(0.01, 60.0)
        )
        flush_s = self._declare(
            "flush_period_s",
            1.0,
            "chunk flush period (wall): what a crash loses [s]",
            floating=(0.01, 3600.0),
        )
        self.status_period_s = self._declare(
            "status_period_s",
            10.0,
            "period of the 'recorded N messages' log line (wall) [s]",
            floating=(0.01, 3600.0),
        )
        chunk = self._declare(
            "chunk_size_bytes",
            256 * 1024,
            "MCAP chunk size (uncompressed) [bytes]",
            integer=(1024, 1 << 30),
        )
        compression = self._declare(
            "compression", "none", f"MCAP chunk compression: {', '.join(COMPRESSIONS)}"
        )
        max_size = self._declare(
            "max_bag_size_bytes",
            0,
            f"split at this file size (0: never; else >= {MIN_SPLIT_SIZE_BYTES}) [bytes]",
            integer=(0, 1 << 62),
        )
        max_duration = self._declare(
            "max_bag_duration_s",
            0.0,
            "split when a file spans more than this, log time (0: never) [s]",
            floating=(0.0, 1e9),
        )
        self.single_publisher = set(
            self._declare(
                "single_publisher_topics",
                list(SINGLE_PUBLISHER_TOPICS),
                "topics that must have one publisher: a second one is warned about",
            )
        )
        gnss = [
            self._declare(f"gnss_{axis}_m", 0.0, f"GNSS antenna {axis} in base_link [m]")
            for axis in "xyz"
        ]
        self.transforms = sensor_transforms(scenario, gnss_m=gnss)
        self.writer = BagWriter(
            Path(output or default_output()),
            chunk_size_bytes=chunk,
            compression=compression,
            max_bag_size_bytes=max_size,
            max_bag_duration_s=max_duration,
            custom_data={"scenario": scenario.name, "seed": str(scenario.seed)},
        )
        self.ignored: set[str] = set()
        self.subscriptions_by_topic: dict[str, Any] = {}
        #: Per topic, the publishers seen: GID (hex) -> node name.
        self.publishers_by_topic: dict[str, dict[str, str]] = {}
        self.mixed: set[str] = set()
        #: The recorder's own /tf_static is still to be written (if the filter takes it).
        self._tf_pending = self._selected(names.TF_STATIC)
        self._last_status_count = -1
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._steady = steady
        self._last_status_ns = steady.now().nanoseconds
        self.create_timer(discovery_s, self._discover, clock=steady)
        self.create_timer(flush_s, self._flush, clock=steady)
        self.get_logger().info(f"recording to {self.writer.path}")
        self._discover()

    def _declare(
        self,
        name: str,
        default: Any,
        description: str,
        *,
        integer: tuple[int, int] | None = None,
        floating: tuple[float, float] | None = None,
    ) -> Any:
        descriptor = ParameterDescriptor(description=description, read_only=True)
        if integer is not None:
            descriptor.integer_range = [
                IntegerRange(from_value=integer[0], to_value=integer[1], step=0)
            ]
        if floating is not None:
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=floating[0], to_value=floating[1], step=0.0)
            ]
        try:
            value = self.declare_parameter(name, default, descriptor).value
        except Exception as exc:  # rclpy raises several types for a bad override
            raise ParameterError(f"parameter '{name}': {exc}") from None
        return [] if value is None else value

    def _compile(self, name: str, default: str) -> re.Pattern[str] | None:
        text = self._declare(name, default, f"{name} of topic names ('' : none)")
        try:
            return re.compile(text) if text else None
        except re.error as exc:
            raise ParameterError(f"parameter '{name}': bad regular expression ({exc})") from None

    def _selected(self, topic: str) -> bool:
        """Whether the filter takes ``topic`` (rosbag2's: select, then exclude)."""
        if topic in self.exclude_topics:
            return False
        if self.exclude is not None and self.exclude.search(topic):
            return False
        if not self.topic_list and self.regex is None:
            return True
        return topic in self.topic_list or bool(self.regex and self.regex.search(topic))

    def _wanted(self, topic: str) -> bool:
        # The graph's /tf_static is not subscribed to: the recorder writes its own.
        return topic != names.TF_STATIC and self._selected(topic)

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.ignored or not self._wanted(topic):
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            self._note_publishers(topic, infos)
            if topic in self.writer.topics:
                # A topic's offered QoS is fixed when it is registered, as rosbag2's recorder
                # does: metadata.yaml and the MCAP channel must hold the same list, or rosbags
                # pairs neither and reads none of the topic's messages.
                continue
            self._subscribe(topic, types, infos, [info.qos_profile for info in infos])

    def _note_publishers(self, topic: str, infos: list[Any]) -> None:
        """Keep who publishes ``topic``; warn at a second publisher of a single-source one."""
        seen = self.publishers_by_topic.setdefault(topic, {})
        new = [endpoint_identity(info) for info in infos]
        new = [(gid, node) for gid, node in new if gid not in seen]
        if not new:
            return
        seen.update(new)
        if topic in self.single_publisher and len(seen) > 1:
            self.mixed.add(topic)
            who = ", ".join(f"{node} (gid {gid})" for gid, node in seen.items())
            self.get_logger().warning(
                f"{topic} has {len(seen)} publishers, where the graph has one: {who}; the bag "
                "mixes their messages (custom_data 'publishers' of the bag names them)"
            )
        self.writer.custom_data["publishers"] = json.dumps(
            {
                name: [{"gid": gid, "node": node} for gid, node in found.items()]
                for name, found in sorted(self.publishers_by_topic.items())
            }
        )
        if self.mixed:
            self.writer.custom_data["multiple_publishers"] = ",".join(sorted(self.mixed))

    def _subscribe(
        self, topic: str, types: list[str], infos: list[Any], offered: list[Any]
    ) -> None:
        msgtype = types[0]
        if len(types) > 1:
            self.get_logger().warning(f"{topic}: several types {types}; recording {msgtype}")
        cls = message_class(msgtype)
        if cls is None:
            self.ignored.add(topic)
            self.get_logger().warning(f"{topic}: type {msgtype} is not installed; not recorded")
            return
        digest = str(getattr(infos[0], "topic_type_hash", "") or "")
        try:
            self.writer.add_topic(
                topic,
                msgtype,
                offered_qos=[bag_profile(p) for p in offered],
                type_hash=digest if digest.startswith("RIHS01_") else None,
            )
        except BagError as exc:
            self.ignored.add(topic)
            self.get_logger().warning(f"{topic}: not recorded ({exc})")
            return
        self.subscriptions_by_topic[topic] = self.create_subscription(
            cls,
            topic,
            functools.partial(self._on_message, topic),
            subscription_profile(offered, self.queue_depth),
            raw=True,
        )
        self.get_logger().info(f"recording {topic} ({msgtype})")

    def _on_message(self, topic: str, data: bytes) -> None:
        now_ns = self.get_clock().now().nanoseconds
        if self._tf_pending:
            self._write_tf_static(now_ns)
        # Take what else has queued up on this topic in the same callback (a graph at factor 0
        # sends bursts): one executor round per burst instead of one per message. They are
        # logged at this receive time (the clock does not move inside a callback).
        subscription = self.subscriptions_by_topic.get(topic)
        messages = [data] if subscription is None else queued(subscription, data, _BURST)
        for message in messages:
            self._write(topic, now_ns, message)

    def _write(self, topic: str, t_ns: int, data: bytes) -> None:
        try:
            self.writer.write(topic, t_ns, data)
        except BagWriteError as exc:
            raise NodeFailure(f"recording stopped: {exc}") from None

    def drain(self) -> None:
        """On a stop request: write what was delivered but not yet taken, on every topic, at
        the current receive time (the launcher stops the recorder last)."""
        now_ns = self.get_clock().now().nanoseconds
        for topic, subscription in self.subscriptions_by_topic.items():
            for message in taken(subscription, 1_000_000):
                if self._tf_pending:
                    self._write_tf_static(now_ns)
                self._write(topic, now_ns, message)

    def _write_tf_static(self, t_ns: int) -> None:
        latched = bag_qos.QosProfile(depth=1, durability="transient_local")
        self.writer.add_topic(names.TF_STATIC, TF_STATIC_TYPE, offered_qos=[latched])
        self._tf_pending = False
        self._write(names.TF_STATIC, t_ns, tf_static_cdr(self.transforms, t_ns))

    def _flush(self) -> None:
        if self.writer.closed:
            return
        try:
            self.writer.flush()
        except BagWriteError as exc:
            raise NodeFailure(f"recording stopped: {exc}") from None
        count = self.writer.message_count
        now_ns = self._steady.now().nanoseconds
        due = now_ns - self._last_status_ns >= self.status_period_s * 1e9
        if count != self._last_status_count and due:
            self._last_status_count = count
            self._last_status_ns = now_ns
            per_topic = ", ".join(f"{t.name} {t.count}" for t in self.writer.topics.values())
            self.get_logger().info(f"recorded {count} messages: {per_topic}")

    def close(self) -> None:
        """Close the bag (summary, metadata record, metadata.yaml); called on every exit."""
        if self.writer.closed:
            return
        try:
            self.writer.close()
        except BagWriteError as exc:
            raise NodeFailure(f"closing the bag: {exc}") from None
        per_topic = ", ".join(f"{t.name} {t.count}" for t in self.writer.topics.values())
        sys.stderr.write(
            f"recorder: closed {self.writer.path} with {self.writer.message_count} messages"
            f" in {len(self.writer.files)} file(s) ({per_topic})\n"
        )
        sys.stderr.flush()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vbi_ros recorder_node``."""
    return run_node(RecorderNode, args, name="recorder")


if __name__ == "__main__":
    sys.exit(main())
