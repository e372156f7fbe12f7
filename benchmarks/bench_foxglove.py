"""What ``vbi launch --foxglove`` costs the live graph (``make bench``).

Paired, alternating runs of the KPH graph as fast as possible with the recorder on (as in
``bench_graph.py``), each on its own ``ROS_DOMAIN_ID``: one without the foxglove node, one with
it and no client connected. The figure is the simulator's achieved real-time factor (its
closing line, from the first step to the last acknowledgement); the issue's target is that the
median factor with ``--foxglove`` is within 10 % of the median without it. A last run has a
slow viewer: a Foxglove WebSocket client that subscribes to every channel and then reads one
message every 50 ms; the recorder must still get every message (the counts of
``bench_graph.expected_counts``) and the bag be closed. Exit status 1 if the target is missed
or the slow viewer cost the recorder a message.

``python benchmarks/bench_foxglove.py --pairs 3 --duration 15`` (the defaults).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

from bench_graph import _DONE, expected_counts, graph_env, launch_command, recorded_counts

PAIRS = 3
DURATION_S = 15.0


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _factor(
    duration_s: float, bag: Path, port: int | None, started: Callable[[], None] | None = None
) -> float:
    """The simulator's achieved factor of one recorded run (with the foxglove node on
    ``port`` if given), on a domain of its own for the whole run; ``started`` is called
    once the graph's process runs."""
    from domain_coordinator import domain_id

    extra = () if port is None else ("--foxglove-port", str(port))
    with domain_id() as domain:
        proc = subprocess.Popen(
            launch_command(0.0, duration_s, bag, *extra),
            env=graph_env(domain),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        if started is not None:
            started()
        out, err = proc.communicate(timeout=900)
    match = _DONE.search(out)
    if proc.returncode != 0 or match is None:
        raise RuntimeError(f"vbi launch failed ({proc.returncode}): {err[-500:]}")
    return float(match.group(4))


def _slow_viewer(port: int, stop: threading.Event, counts: dict[str, int]) -> None:
    """Subscribe to every channel, then read one message per 50 ms until ``stop``."""
    from tornado.websocket import websocket_connect

    async def view() -> None:
        deadline = time.monotonic() + 120.0
        while True:
            try:
                ws = await websocket_connect(
                    f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"]
                )
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                await asyncio.sleep(0.2)
        subscribed = 0
        while not stop.is_set():
            try:
                frame = await asyncio.wait_for(ws.read_message(), timeout=1.0)
            except TimeoutError:
                continue
            if frame is None:
                break
            if isinstance(frame, str):
                data = json.loads(frame)
                if data["op"] == "advertise":
                    subs = []
                    for channel in data["channels"]:
                        subscribed += 1
                        subs.append({"id": subscribed, "channelId": channel["id"]})
                    await ws.write_message(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            counts["messages"] = counts.get("messages", 0) + 1
            await asyncio.sleep(0.05)
        counts["channels"] = subscribed
        ws.close()

    asyncio.run(view())


def main(pairs: int = PAIRS, duration_s: float = DURATION_S) -> int:
    without: list[float] = []
    with_foxglove: list[float] = []
    for index in range(pairs):
        # Alternate which goes first, so that a drift of the machine's load favours neither.
        order = (None, _free_port()) if index % 2 == 0 else (_free_port(), None)
        for port in order:
            with tempfile.TemporaryDirectory(prefix="vbi-bench-foxglove-") as tmp:
                factor = _factor(duration_s, Path(tmp) / "bag", port)
            (without if port is None else with_foxglove).append(factor)
            label = "without foxglove" if port is None else "with --foxglove, no client"
            print(f"  pair {index + 1}: {label:>26s}: x{factor:.2f}", flush=True)
    base, served = statistics.median(without), statistics.median(with_foxglove)
    ratio = served / base
    print(
        f"graph kph (factor 0, recorder on): median x{base:.2f} without the foxglove node, "
        f"x{served:.2f} with it and no client ({pairs} alternating pairs, {duration_s:g} s "
        f"simulated): ratio {ratio:.3f} (target >= 0.90)",
        flush=True,
    )

    port = _free_port()
    stop = threading.Event()
    seen: dict[str, int] = {}
    viewer = threading.Thread(target=_slow_viewer, args=(port, stop, seen), daemon=True)
    with tempfile.TemporaryDirectory(prefix="vbi-bench-foxglove-") as tmp:
        bag = Path(tmp) / "bag"
        factor = _factor(duration_s, bag, port, viewer.start)
        stop.set()
        viewer.join(timeout=10.0)
        counts, complete = recorded_counts(bag)
    short = {
        topic: f"{counts.get(topic, 0)}/{count}"
        for topic, count in expected_counts(duration_s).items()
        if counts.get(topic, 0) != count
    }
    print(
        f"graph kph with a slow Foxglove viewer ({seen.get('channels', 0)} channels, "
        f"{seen.get('messages', 0)} messages read at 20 per s): x{factor:.2f}; recorder "
        + ("got every message" if not short and complete else f"LOST MESSAGES {short}"),
        flush=True,
    )
    return 0 if ratio >= 0.9 and not short and complete else 1


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=PAIRS, help="alternating pairs of runs")
    parser.add_argument("--duration", type=float, default=DURATION_S, help="simulated s")
    options = parser.parse_args()
    sys.exit(main(options.pairs, options.duration))
