"""Foxglove node: every topic of the graph, live, over the Foxglove WebSocket protocol.

The server is ``foxglove-sdk``'s (:func:`foxglove.start_server`, bound to ``host``:``port``,
127.0.0.1:8765 by default; ``port`` 0 takes a free one, and the node logs the address it
serves). Every ``discovery_period_s`` (wall) the node lists the graph's topics and advertises
each new one that has a publisher (minus ``exclude_regex``) as a channel of CDR messages with
the full ``ros2msg`` schema that rosbag2 and the recorder write
(:func:`vbi_ros.bag.definitions.message_definition`), so that Foxglove decodes them as it
decodes a bag. Messages are relayed raw (the publisher's CDR bytes, nothing decoded), logged at
their receive time under the graph's clock (``use_sim_time``, set while something is relayed).

Cost: nothing is subscribed in ROS until a Foxglove client subscribes to a channel (not even
``/clock``: the node takes the graph's clock only then); when its last client unsubscribes (or
disconnects), the ROS subscription goes. So with no viewer the node only lists topics twice a
second. A viewer never slows the graph nor takes samples from the
recorder: streams are subscribed best effort, keep last ``queue_depth`` (a reliable publisher
serves a best-effort subscriber without waiting for it, and DDS drops what a slow subscriber
has not taken), latched topics (``/tf_static``, ``/bridge/markers``, ``/bridge/modes``) reliable
and transient local with the publishers' depth, which do not wait either; the server keeps at
most ``message_backlog_size`` messages per client and drops the oldest for a slow one.
"""

from __future__ import annotations

import functools
import re
import sys
import threading
from collections.abc import Callable
from typing import Any

import foxglove
from foxglove.websocket import ServerListener
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription

from vbi_ros.bag.definitions import message_definition
from vbi_ros.bag.errors import DefinitionError
from vbi_ros.nodes.recorder_node import DEFAULT_EXCLUDE, message_class
from vbi_ros.nodes.runner import NodeFailure, queued, run_node, use_sim_time
from vbi_ros.parameters import ParameterError, declare_ranged

#: Default of ``port``: Foxglove's own default for a WebSocket connection.
DEFAULT_PORT = 8765
#: Most queued messages of one topic relayed in one callback.
_BURST = 64
#: Longest wait for the server to stop at the node's end, s.
_STOP_S = 1.0


class _Subscribers(ServerListener):
    """The server's listener (``foxglove.websocket.ServerListener``): which clients subscribe
    to which topic. Called from the server's threads; read by the node's executor."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._clients: dict[str, set[int]] = {}
        #: Called (from the server's thread) after each change: wakes the node's executor.
        self.notify: Callable[[], None] = lambda: None

    def on_subscribe(self, client: Any, channel: Any) -> None:
        with self._lock:
            self._clients.setdefault(channel.topic, set()).add(int(client.id))
        self.notify()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        with self._lock:
            self._clients.get(channel.topic, set()).discard(int(client.id))
        self.notify()

    def wanted(self) -> dict[str, frozenset[int]]:
        """The topics that at least one client subscribes to, with those clients' ids."""
        with self._lock:
            return {topic: frozenset(ids) for topic, ids in self._clients.items() if ids}


def relay_profile(offered: list[QoSProfile], depth: int) -> QoSProfile:
    """The QoS of the node's subscription to a topic with publishers ``offered``: latched
    topics (every publisher transient local) reliable and transient local, so that a viewer
    gets their last message; the others best effort, keep last ``depth``."""
    latched = bool(offered) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered
    )
    if latched:
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=max(max(int(p.depth) for p in offered), 1),
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


class FoxgloveNode(Node):
    """Serves the graph's topics to Foxglove clients (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__("foxglove")
        host = self._declare_string("host", "127.0.0.1", "address the server binds to")
        port = declare_ranged(
            self, "port", DEFAULT_PORT, "WebSocket port (0: a free one, logged)", 0, 65535
        )
        exclude = self._declare_string(
            "exclude_regex", DEFAULT_EXCLUDE, "topics not served (regular expression)"
        )
        try:
            self.exclude = re.compile(exclude) if exclude else None
        except re.error as exc:
            raise ParameterError(f"parameter 'exclude_regex': bad expression ({exc})") from None
        discovery_s = declare_ranged(
            self, "discovery_period_s", 0.5, "topic discovery period (wall) [s]", 0.01, 60.0
        )
        self.queue_depth = declare_ranged(
            self,
            "queue_depth",
            100,
            "best-effort subscription depth of a viewed stream (messages)",
            1,
            100000,
        )
        backlog = declare_ranged(
            self,
            "message_backlog_size",
            1024,
            "messages buffered per client; the oldest is dropped for a slow one",
            1,
            1_000_000,
        )
        self.listener = _Subscribers()
        self.foxglove_context = foxglove.Context()
        try:
            self.server = foxglove.start_server(
                name="vbi",
                host=host,
                port=port,
                server_listener=self.listener,
                context=self.foxglove_context,
                message_backlog_size=backlog,
            )
        except Exception as exc:  # the SDK raises its own error types (e.g. port in use)
            raise NodeFailure(f"cannot serve on {host}:{port}: {exc}") from None
        self.port = int(self.server.port)
        self.channels: dict[str, foxglove.Channel] = {}
        self.types: dict[str, str] = {}
        self.relays: dict[str, Subscription] = {}
        self.ignored: set[str] = set()
        self._sim_time = False
        #: Per relayed topic, the clients it was subscribed for.
        self._served: dict[str, frozenset[int]] = {}
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(discovery_s, self._discover, clock=steady)
        # A guard condition, triggered from the server's thread, runs _follow in the executor.
        wake = self.create_guard_condition(self._follow)
        self.listener.notify = wake.trigger
        self.get_logger().info(
            f"Foxglove WebSocket server on ws://{host}:{self.port} (Foxglove: Open connection, "
            "Foxglove WebSocket)"
        )
        self._discover()

    def _declare_string(self, name: str, default: str, description: str) -> str:
        descriptor = ParameterDescriptor(description=description, read_only=True)
        value = self.declare_parameter(name, default, descriptor).value
        if not isinstance(value, str):
            raise ParameterError(f"parameter '{name}': expected a string, got {value!r}")
        return value

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.channels or topic in self.ignored:
                continue
            if self.exclude is not None and self.exclude.search(topic):
                self.ignored.add(topic)
                continue
            if not self.get_publishers_info_by_topic(topic):
                continue
            msgtype = types[0]
            try:
                definition = message_definition(msgtype)
            except DefinitionError as exc:
                self.ignored.add(topic)
                self.get_logger().warning(f"{topic}: not served ({exc})")
                continue
            if message_class(msgtype) is None:
                self.ignored.add(topic)
                self.get_logger().warning(f"{topic}: type {msgtype} is not installed; not served")
                continue
            schema = foxglove.Schema(
                name=msgtype, encoding="ros2msg", data=definition.encode("utf-8")
            )
            self.types[topic] = msgtype
            self.channels[topic] = foxglove.Channel(
                topic, message_encoding="cdr", schema=schema, context=self.foxglove_context
            )

    def _follow(self) -> None:
        """Subscribe in ROS to what the clients subscribe to, and only that. A latched topic
        that a new client subscribes to is subscribed anew, so that its publishers send their
        last message again (an earlier client gets it twice)."""
        clients = {t: ids for t, ids in self.listener.wanted().items() if t in self.channels}
        wanted = set(clients)
        for topic in sorted(set(self.relays)):
            latched = self.relays[topic].qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
            newcomer = latched and not clients.get(topic, frozenset()) <= self._served[topic]
            if topic not in wanted or newcomer:
                self.destroy_subscription(self.relays.pop(topic))
        self._served = clients
        if wanted and not self._sim_time:
            # The graph's clock only while something is relayed: its /clock subscription
            # alone takes every tick (hundreds per wall second as fast as possible).
            use_sim_time(self)
            self._sim_time = True
        elif not wanted and self._sim_time:
            self.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, False)])
            self._sim_time = False
        for topic in sorted(wanted - set(self.relays)):
            infos = self.get_publishers_info_by_topic(topic)
            self.relays[topic] = self.create_subscription(
                message_class(self.types[topic]),
                topic,
                functools.partial(self._on_message, topic),
                relay_profile([info.qos_profile for info in infos], self.queue_depth),
                raw=True,
            )

    def _on_message(self, topic: str, data: bytes) -> None:
        channel = self.channels[topic]
        now_ns = self.get_clock().now().nanoseconds
        subscription = self.relays.get(topic)
        messages = [data] if subscription is None else queued(subscription, data, _BURST)
        for message in messages:
            channel.log(bytes(message), log_time=now_ns)

    def close(self) -> None:
        """Stop the server (its clients see the connection close), waiting at most
        ``_STOP_S``: the server's graceful close waits for a slow client to read its backlog."""
        stopping = threading.Thread(target=self.server.stop, name="foxglove-stop", daemon=True)
        stopping.start()
        stopping.join(timeout=_STOP_S)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vbi_ros foxglove_node``."""
    return run_node(FoxgloveNode, args, name="foxglove")


if __name__ == "__main__":
    sys.exit(main())
