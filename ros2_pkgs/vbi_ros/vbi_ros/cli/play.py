"""``vbi play BAG``: republish a bag with its recorded QoS and timing, and ``/clock``.

Runs the player node (:mod:`vbi_ros.nodes.player_node`) in this process until the bag (or,
with ``--loop``, Ctrl-C) ends. The bag's own ``/clock`` is dropped: the player publishes the
playback time at ``--clock`` Hz. With ``--start-paused``, playback waits until the node's
``paused`` parameter is set to false (or its ``~/pause`` service is called with ``data:
false``). With ``--interactive``, the keyboard drives it: space or ``p`` pauses and resumes,
``q`` quits (stdin is read in its own thread, one key at a time from a terminal, else line
by line). ``--foxglove`` serves the replay to Foxglove on ws://127.0.0.1:8765
(``--foxglove-port``). JSON (``--json``): ``{"bag", "rate", "passes",
"interrupted", "published": {topic: n}, "skipped": {topic: why}}``.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import subprocess
import sys
import threading
import time
from typing import TYPE_CHECKING, Any

from vbi_ros import names
from vbi_ros.cli.common import CliError, CommandResult, Progress
from vbi_ros.cli.info import warn

if TYPE_CHECKING:
    from collections.abc import Iterator
    from typing import TextIO

    from vbi_ros.bag.reader import BagReader
    from vbi_ros.nodes.player_node import PlayerNode

HELP = "replay a bag with /clock (recorded QoS and timing)"
#: The command reads no scenario: without --preset, --scenario or --seed none is loaded.
USES_SCENARIO = False


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``ros2 bag play`` that a replay of this graph needs."""
    parser.add_argument("bag", metavar="BAG", help="bag directory, .mcap or .db3 file")
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    parser.add_argument("--loop", action="store_true", help="start over at the end")
    parser.add_argument(
        "--start-offset", type=float, default=0.0, metavar="S", help="skip S s of the bag's start"
    )
    parser.add_argument(
        "--duration", type=float, default=0.0, metavar="S", help="play S s of bag time (0: all)"
    )
    parser.add_argument("--topics", nargs="+", default=[], metavar="TOPIC", help="only these")
    parser.add_argument(
        "--exclude-topics", nargs="+", default=[], metavar="TOPIC", help="never these"
    )
    parser.add_argument(
        "--clock", type=float, default=100.0, metavar="HZ", help="/clock rate, wall (default 100)"
    )
    parser.add_argument(
        "--start-paused", action="store_true", help="wait for `paused` to be set false"
    )
    parser.add_argument(
        "--reliability",
        choices=("recorded", "reliable", "best_effort"),
        default="recorded",
        help="QoS reliability offered (default: as recorded; reliable also serves "
        "best-effort subscribers)",
    )
    parser.add_argument(
        "--interactive",
        action="store_true",
        help="keys on stdin: space or p pauses and resumes, q quits",
    )
    parser.add_argument(
        "--wait-for",
        nargs="+",
        default=[],
        metavar="TOPIC",
        help="start once each of these topics has a subscriber",
    )
    parser.add_argument(
        "--foxglove",
        action="store_true",
        help="serve the replay to Foxglove over its WebSocket protocol (a foxglove node)",
    )
    parser.add_argument(
        "--foxglove-port",
        type=int,
        metavar="PORT",
        help="the Foxglove server's port on 127.0.0.1 (default 8765; 0: a free one, logged; "
        "implies --foxglove)",
    )


#: The foxglove node's line once its server listens (:class:`vbi_ros.nodes.foxglove_node`).
_SERVING = "Foxglove WebSocket server on ws://"
#: Longest wait for the foxglove node's server to listen, s (its start-up imports take ~2 s).
_SERVE_TIMEOUT_S = 60.0


@contextlib.contextmanager
def _foxglove_node(args: argparse.Namespace) -> Iterator[None]:
    """With ``--foxglove``: the foxglove node (:mod:`vbi_ros.nodes.foxglove_node`) as a process
    beside the player, its output forwarded to stderr, ended by its pid (SIGINT first) after the
    player; it also ends if this process dies (it watches its parent's pid, as under ``vbi
    launch``). The playback starts once the server listens, so that a viewer can see it from
    the start.

    Raises:
        CliError: the node ended before it served (e.g. ``--foxglove-port`` in use; its own
            line says why) or did not serve within ``_SERVE_TIMEOUT_S``.
    """
    port = getattr(args, "foxglove_port", None)
    if not getattr(args, "foxglove", False) and port is None:
        yield
        return
    if port is not None and not 0 <= port <= 65535:
        raise CliError(f"--foxglove-port {port}: a port is 0 (a free one) to 65535")
    from vbi_ros.launcher import LAUNCHER_PID_VARIABLE, NodeSpec, node_command, node_environment

    command = node_command(NodeSpec("vbi_ros", "foxglove_node", "foxglove"), [])
    if port is not None:
        command += ["-p", f"port:={port}"]
    env = node_environment(os.environ)
    env[LAUNCHER_PID_VARIABLE] = str(os.getpid())
    process = subprocess.Popen(
        command, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    serving = threading.Event()
    last: list[str] = []

    def forward() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            sys.stderr.write(line)
            sys.stderr.flush()
            if line.strip():
                last[:] = [line.strip()]
            if _SERVING in line:
                serving.set()

    forwarding = threading.Thread(target=forward, name="foxglove-output", daemon=True)
    forwarding.start()
    try:
        deadline = time.monotonic() + _SERVE_TIMEOUT_S
        while not serving.wait(0.05):
            if process.poll() is not None:
                forwarding.join(timeout=1.0)
                why = last[0] if last else f"exit status {process.returncode}"
                raise CliError(f"--foxglove: the foxglove node ended before it served ({why})")
            if time.monotonic() > deadline:
                raise CliError(
                    f"--foxglove: the foxglove node did not serve within {_SERVE_TIMEOUT_S:g} s"
                )
        yield
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if process.poll() is not None:
                break
            process.send_signal(sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(timeout=5.0)
        forwarding.join(timeout=1.0)


def _keys(stream: TextIO) -> Iterator[str]:
    """The keys typed on ``stream``: one at a time from a terminal (which is put in cbreak
    mode by :func:`_keyboard`), else one per line (an empty line is a space)."""
    if stream.isatty():
        while key := os.read(stream.fileno(), 1).decode("utf-8", errors="replace"):
            yield key
        return
    for line in stream:
        yield line.strip().lower()[:1] or " "


@contextlib.contextmanager
def _keyboard(nodes: list[PlayerNode], stream: TextIO) -> Iterator[None]:
    """Read keys in a daemon thread while the player runs: space or ``p`` toggles
    ``paused``, ``q`` stops the player as Ctrl-C does. The terminal's mode is restored at
    the end."""

    def toggle_or_quit() -> None:
        for key in _keys(stream):
            if key == "q":
                os.kill(os.getpid(), signal.SIGINT)  # the node runner's stop, as Ctrl-C
                return
            if key in (" ", "p") and nodes:
                nodes[0].set_paused(not nodes[0].paused)
                sys.stderr.write("paused\n" if nodes[0].paused else "playing\n")
                sys.stderr.flush()

    saved: list[Any] | None = None
    if stream.isatty():
        import termios
        import tty

        saved = termios.tcgetattr(stream.fileno())
        tty.setcbreak(stream.fileno())
    sys.stderr.write("keys: space or p pauses and resumes, q quits\n")
    sys.stderr.flush()
    threading.Thread(target=toggle_or_quit, name="keyboard", daemon=True).start()
    try:
        yield
    finally:
        if saved is not None:
            import termios

            termios.tcsetattr(stream.fileno(), termios.TCSADRAIN, saved)


def _check_playable(reader: BagReader, config: Any) -> None:
    """Refuse what would play nothing or cannot be published, naming the bag and topic.

    Raises:
        CliError: ``--start-offset`` at or past the bag's end, or a selected topic whose
            channel has no schema (its message type is unknown).
    """
    length_s = (
        (reader.end_ns - reader.start_ns) / 1e9
        if reader.start_ns is not None and reader.end_ns is not None
        else 0.0
    )
    if config.start_offset_s > 0.0 and config.start_offset_s >= length_s:
        raise CliError(
            f"--start-offset {config.start_offset_s:g} s is past the end of {reader.path} "
            f"({length_s:g} s long): nothing to play"
        )
    for name, topic in reader.topics.items():
        if name == names.CLOCK or name in config.exclude_topics:
            continue
        if config.topics and name not in config.topics:
            continue
        if not topic.msgtype:
            raise CliError(
                f"{reader.path}: topic {name} has no schema (its message type is unknown); "
                f"leave it out with --exclude-topics {name}"
            )


def run(args: argparse.Namespace, scenario: Any, progress: Progress) -> CommandResult:
    """Play ``args.bag``; return what was published."""
    from sim_core.errors import ConfigError
    from vbi_ros.bag.reader import BagReader
    from vbi_ros.nodes.player_node import PlayerConfig, PlayerNode
    from vbi_ros.nodes.runner import run_node

    for option, value in (
        ("--rate", args.rate),
        ("--start-offset", args.start_offset),
        ("--duration", args.duration),
        ("--clock", args.clock),
    ):
        if not math.isfinite(value):
            raise CliError(f"{option} {value!r} must be a finite number")
    reader = BagReader(args.bag)
    warn("play", reader.warnings)
    try:
        config = PlayerConfig(
            bag=str(args.bag),
            rate=args.rate,
            loop=args.loop,
            start_offset_s=args.start_offset,
            duration_s=args.duration,
            topics=tuple(args.topics),
            exclude_topics=tuple(args.exclude_topics),
            clock_hz=args.clock,
            start_paused=args.start_paused,
            wait_for=tuple(args.wait_for),
            reliability=args.reliability,
        )
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    for name in (*config.topics, *config.wait_for):
        if name not in reader.topics:
            raise CliError(f"{args.bag}: no topic {name} in the bag")
    _check_playable(reader, config)
    nodes: list[PlayerNode] = []

    def factory() -> PlayerNode:
        nodes.append(PlayerNode(config, reader))
        return nodes[-1]

    progress.note(f"playing {args.bag} at rate {config.rate:g}")
    keyboard = _keyboard(nodes, sys.stdin) if args.interactive else contextlib.nullcontext()
    with keyboard, _foxglove_node(args):
        status = run_node(factory, ["vbi-play"], name="vbi play")
    if not nodes:
        raise CliError(f"{args.bag}: the player could not start")
    result = nodes[0].result
    data = {
        "bag": str(args.bag),
        "rate": config.rate,
        "passes": result.passes,
        "interrupted": result.interrupted,
        "published": result.published,
        "skipped": result.skipped,
    }
    total = sum(result.published.values())
    lines = [
        f"{args.bag}: published {total} messages in {result.passes} pass(es)"
        + (" (interrupted)" if result.interrupted else "")
    ]
    lines += [f"  {topic}: {count}" for topic, count in result.published.items()]
    lines += [f"  {topic}: skipped ({why})" for topic, why in result.skipped.items()]
    return CommandResult(data=data, text="\n".join(lines), exit_code=status)
