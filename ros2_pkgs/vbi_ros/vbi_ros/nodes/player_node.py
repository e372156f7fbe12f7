"""Player node: republish a bag with its recorded QoS and timing, and publish ``/clock``.

Messages go out raw (the recorded CDR bytes) at their log times scaled by ``rate``: a message
logged ``dt`` after the start is published ``dt / rate`` of wall time after playback began.
The bag's own ``/clock`` is dropped; the player is the clock source and publishes the
playback time on ``/clock`` at ``clock_hz`` (wall), so nodes with ``use_sim_time`` run on
the bag's time. Each topic's publisher takes the recorded offered QoS (reliable / transient
local only if every recorded publisher was; keep-last of the recorded depth, or
``queue_depth`` where the depth was not discovered; ``reliability`` can force reliable,
which best-effort subscribers accept too, for a bag of a best-effort sensor played into
the estimator, which asks for reliable). ``paused`` (a parameter, ``vbi param set /player
paused true``, or the ``std_srvs/srv/SetBool`` service ``~/pause``: ``data: true`` pauses,
``false`` resumes) holds the playback clock; ``loop`` starts over, so the clock
jumps back and the estimator resets. ``/tf`` and ``/tf_static`` are played like the other
topics (``tf2_msgs`` is built into the venv, ``ros2_pkgs/tf2_msgs``); a playback that starts
after a latched topic's last message before the start (``--start-offset``: ``/tf_static``,
``/bridge/markers``, ``/bridge/modes``) first publishes that message, as the recorded graph
held it for late joiners, so the static frames are there. Topics whose type is not
installed here are skipped with a warning. The bag reading is
:class:`vbi_ros.bag.reader.BagReader`; this node adapts it to rclpy.
"""

from __future__ import annotations

import itertools
import sys
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import SetBool

from sim_core.errors import ConfigError
from vbi_ros import conversions, names, qos
from vbi_ros.bag import qos as bag_qos
from vbi_ros.bag.reader import BagReader, RawMessage
from vbi_ros.nodes.recorder_node import message_class
from vbi_ros.nodes.runner import run_node
from vbi_ros.parameters import ParameterError

NS_PER_S = 1_000_000_000
RELIABILITY_CHOICES = ("recorded", "reliable", "best_effort")


@dataclass(frozen=True)
class PlayerConfig:
    """What and how to play.

    Attributes:
        bag: bag directory or ``.mcap`` file.
        rate: playback speed factor (1 = recorded timing).
        loop: start over at the end, until stopped.
        start_offset_s: skip this much of the bag's start [s].
        duration_s: play at most this much bag time [s] (0: to the end).
        topics: play only these topics (empty: all).
        exclude_topics: never play these topics.
        clock_hz: ``/clock`` publication rate, wall time [Hz] (0: no /clock).
        start_paused: begin with ``paused`` set.
        wait_for: before playing, wait until each of these topics has a subscriber.
        reliability: ``recorded`` (as the bag says), or ``reliable`` / ``best_effort`` for
            every topic (a reliable offer also serves best-effort subscribers, so
            ``reliable`` lets the estimator, which asks for reliable, take a bag of a
            best-effort sensor).
        queue_depth: publisher depth where the recorded one is unknown.
    """

    bag: str
    rate: float = 1.0
    loop: bool = False
    start_offset_s: float = 0.0
    duration_s: float = 0.0
    topics: tuple[str, ...] = ()
    exclude_topics: tuple[str, ...] = ()
    clock_hz: float = 100.0
    start_paused: bool = False
    wait_for: tuple[str, ...] = ()
    reliability: str = "recorded"
    queue_depth: int = 10000

    def __post_init__(self) -> None:
        if not self.bag:
            raise ConfigError("bag: a bag path is required")
        if not 0.0 < self.rate <= 1000.0:
            raise ConfigError(f"rate = {self.rate} must be in (0, 1000]")
        if self.start_offset_s < 0.0:
            raise ConfigError(f"start_offset_s = {self.start_offset_s} must be >= 0")
        if self.duration_s < 0.0:
            raise ConfigError(f"duration_s = {self.duration_s} must be >= 0 (0: to the end)")
        if not 0.0 <= self.clock_hz <= 10000.0:
            raise ConfigError(f"clock_hz = {self.clock_hz} must be in [0, 10000]")
        if self.reliability not in RELIABILITY_CHOICES:
            raise ConfigError(
                f"reliability '{self.reliability}' is not one of {list(RELIABILITY_CHOICES)}"
            )
        if self.queue_depth < 1:
            raise ConfigError(f"queue_depth = {self.queue_depth} must be >= 1")


@dataclass
class PlayResult:
    """What a playback published: counts per topic, passes, whether it was stopped early."""

    published: dict[str, int] = field(default_factory=dict)
    passes: int = 0
    skipped: dict[str, str] = field(default_factory=dict)
    interrupted: bool = False


def publisher_profile(
    offered: Sequence[bag_qos.QosProfile], default_depth: int, reliability: str = "recorded"
) -> QoSProfile:
    """The rclpy QoS that offers what the recorded publishers offered."""
    reliable = bool(offered) and all(p.reliability == "reliable" for p in offered)
    if reliability != "recorded":
        reliable = reliability == "reliable"
    latched = bool(offered) and all(p.durability == "transient_local" for p in offered)
    depths = [p.depth for p in offered if p.history == "keep_last" and p.depth > 0]
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(depths) if depths else default_depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class PlayerNode(Node):
    """Plays one bag in a background thread; ``done`` once the playback has ended."""

    def __init__(
        self, config: PlayerConfig | None = None, reader: BagReader | None = None
    ) -> None:
        super().__init__("player")
        self.config = self._configure(config)
        self.reader = reader or BagReader(self.config.bag)
        for warning in self.reader.warnings:
            self.get_logger().warning(warning)
        self.result = PlayResult()
        self.done = False
        self.exit_status = 0
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._lock = threading.Lock()
        self._paused = self.config.start_paused
        self._anchor_wall_ns = 0
        self._anchor_bag_ns = 0
        self._selected = self._select_topics()
        self._outputs = self._make_publishers()
        self._clock_pub = (
            self.create_publisher(conversions.Clock, names.CLOCK, qos.CLOCK)
            if self.config.clock_hz > 0
            else None
        )
        self.add_on_set_parameters_callback(self._on_parameters)
        self.create_service(SetBool, "~/pause", self._on_pause)
        self._thread = threading.Thread(target=self._run, name="player", daemon=True)
        self._thread.start()

    def _configure(self, config: PlayerConfig | None) -> PlayerConfig:
        base = config or PlayerConfig(bag="-")
        values = {
            "bag": base.bag if config else "",
            "rate": base.rate,
            "loop": base.loop,
            "start_offset_s": base.start_offset_s,
            "duration_s": base.duration_s,
            "topics": list(base.topics) or Parameter.Type.STRING_ARRAY,
            "exclude_topics": list(base.exclude_topics) or Parameter.Type.STRING_ARRAY,
            "clock_hz": base.clock_hz,
            "wait_for": list(base.wait_for) or Parameter.Type.STRING_ARRAY,
            "reliability": base.reliability,
            "queue_depth": base.queue_depth,
        }
        values["paused"] = base.start_paused
        read: dict[str, Any] = {}
        for name, value in values.items():
            try:
                read[name] = self.declare_parameter(name, value).value
            except Exception as exc:  # rclpy raises several types for a bad override
                raise ParameterError(f"parameter '{name}': {exc}") from None
        for key in ("topics", "exclude_topics", "wait_for"):
            read[key] = tuple(read[key] or ())
        read["start_paused"] = bool(read.pop("paused"))
        try:
            return replace(base, **read)
        except TypeError as exc:
            raise ConfigError(f"player parameters: {exc}") from None

    def _select_topics(self) -> list[str]:
        available = [t for t in self.reader.topics if t != names.CLOCK]
        unknown = [t for t in self.config.topics if t not in self.reader.topics]
        if unknown:
            raise ConfigError(
                f"{self.config.bag}: no topic {unknown[0]} in the bag "
                f"(it has {', '.join(self.reader.topics) or 'none'})"
            )
        wanted = [t for t in available if not self.config.topics or t in self.config.topics]
        return [t for t in wanted if t not in self.config.exclude_topics]

    def _make_publishers(self) -> dict[str, Publisher]:
        publishers: dict[str, Publisher] = {}
        for name in self._selected:
            topic = self.reader.topics[name]
            cls = message_class(topic.msgtype)
            if cls is None:
                self.result.skipped[name] = f"type {topic.msgtype} is not installed"
                self.get_logger().warning(f"{name}: type {topic.msgtype} not installed; skipped")
                continue
            profile = publisher_profile(
                topic.offered_qos, self.config.queue_depth, self.config.reliability
            )
            publishers[name] = self.create_publisher(cls, name, profile)
            self.result.published[name] = 0
        return publishers

    def _on_parameters(self, params: list[Parameter]) -> SetParametersResult:
        for param in params:
            if param.name == "paused":
                self._set_paused(bool(param.value))
            elif param.name != "use_sim_time":
                return SetParametersResult(successful=False, reason=f"{param.name} is read-only")
        return SetParametersResult(successful=True)

    @property
    def paused(self) -> bool:
        """Whether the playback clock is held."""
        return self._paused

    def set_paused(self, paused: bool) -> None:
        """Hold or release the playback clock through the ``paused`` parameter (so that
        parameter clients read the state that the service or the keyboard set)."""
        self.set_parameters([Parameter("paused", Parameter.Type.BOOL, paused)])

    def _on_pause(self, request: Any, response: Any) -> Any:
        """``~/pause`` (SetBool): ``data`` true pauses, false resumes."""
        was = self._paused
        self.set_paused(bool(request.data))
        response.success = True
        state = "paused" if request.data else "playing"
        response.message = f"{state} (was {'paused' if was else 'playing'})"
        return response

    def _set_paused(self, paused: bool) -> None:
        with self._lock:
            now = self._steady.now().nanoseconds
            if paused and not self._paused:
                self._anchor_bag_ns = self._bag_now(now)
            elif not paused and self._paused:
                self._anchor_wall_ns = now
            self._paused = paused
        self._wake.set()

    def _bag_now(self, wall_ns: int) -> int:
        if self._paused:
            return self._anchor_bag_ns
        return self._anchor_bag_ns + round((wall_ns - self._anchor_wall_ns) * self.config.rate)

    def _window(self) -> tuple[int, int | None]:
        start = (self.reader.start_ns or 0) + round(self.config.start_offset_s * NS_PER_S)
        if self.config.duration_s > 0:
            return start, start + round(self.config.duration_s * NS_PER_S)
        return start, None

    def _run(self) -> None:
        finished = False
        try:
            self._wait_for_subscribers()
            for _ in itertools.count():
                if self._stop.is_set() or not self._play_once():
                    break
                self.result.passes += 1
                if not self.config.loop:
                    finished = True
                    break
            if finished:
                self._drain()
        except Exception as exc:  # report, then end the node: run_node exits with status 1
            if self.context.ok():  # else shut down (SIGINT, SIGTERM) while publishing
                self.get_logger().error(f"playback failed: {exc}")
                self.exit_status = 1
        finally:
            self.result.interrupted = not finished and self.exit_status == 0
            self.done = True

    def _wait_for_subscribers(self) -> None:
        for name in self.config.wait_for:
            publisher = self._outputs.get(name)
            if publisher is None:
                raise ConfigError(f"wait_for: {name} is not played")
            while not self._stop.is_set() and publisher.get_subscription_count() < 1:
                self._stop.wait(0.05)

    def _play_once(self) -> bool:
        start_ns, end_ns = self._window()
        with self._lock:
            self._anchor_wall_ns = self._steady.now().nanoseconds
            self._anchor_bag_ns = start_ns
        self._next_clock_ns = self._anchor_wall_ns
        for message in self._latched_before(start_ns):
            self._publish(message)
        messages = self.reader.messages(
            topics=list(self._outputs), start_ns=start_ns, end_ns=end_ns
        )
        for message in messages:
            if not self._wait_until(message.log_time_ns):
                return False
            self._publish(message)
        return True

    def _latched_before(self, start_ns: int) -> list[RawMessage]:
        """The last message before ``start_ns`` of each played latched topic, in log order."""
        latched = [
            name
            for name, publisher in self._outputs.items()
            if publisher.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
        ]
        if not latched or start_ns <= (self.reader.start_ns or 0):
            return []
        last = {m.topic: m for m in self.reader.messages(topics=latched, end_ns=start_ns)}
        return sorted(last.values(), key=lambda m: m.log_time_ns)

    def _publish(self, message: RawMessage) -> None:
        self._outputs[message.topic].publish(message.data)
        self.result.published[message.topic] += 1

    def _wait_until(self, t_bag_ns: int) -> bool:
        """Sleep until playback time reaches ``t_bag_ns``, publishing /clock on the way."""
        period_ns = round(NS_PER_S / self.config.clock_hz) if self._clock_pub else 0
        while not self._stop.is_set():
            with self._lock:
                wall_ns = self._steady.now().nanoseconds
                bag_ns = self._bag_now(wall_ns)
                paused = self._paused
            if self._clock_pub is not None and wall_ns >= self._next_clock_ns:
                # The clock never runs past the message it waits for.
                stamp_ns = max(min(bag_ns, t_bag_ns), 0)
                self._clock_pub.publish(conversions.clock_message(stamp_ns))
                self._next_clock_ns = max(self._next_clock_ns + period_ns, wall_ns + 1)
            if not paused and bag_ns >= t_bag_ns:
                return True
            wake_ns = self._next_clock_ns if self._clock_pub is not None else wall_ns + NS_PER_S
            if not paused:
                wake_ns = min(wake_ns, wall_ns + round((t_bag_ns - bag_ns) / self.config.rate))
            self._wake.wait(min(max(wake_ns - wall_ns, 0) / NS_PER_S, 0.1))
            self._wake.clear()
        return False

    def _drain(self, timeout_s: float = 30.0) -> None:
        """Let reliable subscribers acknowledge the last messages before the node ends."""
        slice_s = 0.2
        for publisher in self._outputs.values():
            if publisher.qos_profile.reliability != ReliabilityPolicy.RELIABLE:
                continue
            for _ in range(round(timeout_s / slice_s)):
                if self._stop.is_set():
                    return
                if publisher.wait_for_all_acked(Duration(seconds=slice_s)):
                    break

    def close(self) -> None:
        """Stop the playback thread (on SIGINT/SIGTERM or at the end)."""
        self._stop.set()
        self._wake.set()
        self._thread.join(timeout=2.0)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vbi_ros player_node --ros-args -p bag:=BAG``."""
    return run_node(PlayerNode, args, name="player")


if __name__ == "__main__":
    sys.exit(main())
