"""What ``vbi launch --foxglove`` costs the live graph (``make bench``).

Paired, alternating runs of the KPH graph as fast as possible with the recorder on (as in
``bench_graph.py``), each on its own ``ROS_DOMAIN_ID``: one without the foxglove node, one with
it and no client connected. The figure is the simulator's achieved real-time factor (its
closing line, from the first step to the last acknowledgement); the issue's target is that the
factor with ``--foxglove`` is within 10 % of the factor without it. The machine's speed drifts
(on a shared 2-core VM by up to 40 % over minutes), so the figure judged is the median of the
pairs' ratios (the two runs of a pair are adjacent in time); the medians of each side, their
spreads (min-max) and the load average at the start and end are printed beside it, and the
CPU seconds of the nodes (``/proc``: the other nodes' with and without the foxglove node, and
its own), figures that the machine's load blurs far less than wall time; a first,
uncounted run warms the kernels' cache (a cold one compiles them inside the timed stepping).
A last run has a slow viewer: a Foxglove WebSocket client that subscribes to every channel and
then reads one frame every 50 ms; the recorder must still get every message (the counts of
``bench_graph.expected_counts``) and the bag be closed, and the viewer must have read messages
and subscribed to the IMU (else the check proves nothing). Exit status 1 if the target is
missed, the slow viewer cost the recorder a message or read nothing of the IMU.

``python benchmarks/bench_foxglove.py --pairs 3 --duration 15`` (the defaults).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import re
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
#: A node's or the launcher's line that says why a run failed.
_FAILURE = re.compile(r"ERROR|[Ee]rror|failed|exited with status")


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


class _CpuSampler:
    """The CPU seconds (user + system, from ``/proc``) of each node process that ``parent``
    started, sampled every 0.25 s of wall time in a thread while it runs."""

    _NODE = re.compile(rb"vbi_ros\.nodes\.(\w+)_node")

    def __init__(self, parent: int) -> None:
        self.parent = parent
        self.samples: dict[str, list[tuple[float, float]]] = {}
        self._stop = threading.Event()
        self._tick = os.sysconf("SC_CLK_TCK")
        self._thread = threading.Thread(target=self._run, name="cpu-sampler", daemon=True)
        self._thread.start()

    def _children(self) -> dict[int, str]:
        found: dict[int, str] = {}
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                stat = (entry / "stat").read_bytes()
                if int(stat.rsplit(b")", 1)[1].split()[1]) != self.parent:
                    continue
                name = self._NODE.search((entry / "cmdline").read_bytes())
            except (OSError, IndexError, ValueError):
                continue
            if name is not None:
                found[int(entry.name)] = name.group(1).decode()
        return found

    def _cpu_s(self, pid: int) -> float | None:
        try:
            fields = (Path("/proc") / str(pid) / "stat").read_bytes().rsplit(b")", 1)[1].split()
        except OSError:
            return None
        return (int(fields[11]) + int(fields[12])) / self._tick  # utime + stime

    def _run(self) -> None:
        children: dict[int, str] = {}
        while not self._stop.wait(0.25):
            if len(children) < 4:  # the nodes start within the launch's first seconds
                children = self._children() or children
            now = time.monotonic()
            for pid, name in children.items():
                cpu = self._cpu_s(pid)
                if cpu is not None:
                    self.samples.setdefault(name, []).append((now, cpu))

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    def totals(self) -> dict[str, float]:
        """Each node's CPU seconds at its last sample (start-up included)."""
        return {name: samples[-1][1] for name, samples in self.samples.items() if samples}

    def steady_share(self, name: str) -> tuple[float, float]:
        """``name``'s CPU seconds in all, and its use in the middle half of its life (as a
        fraction of one core: past its start-up and before its shutdown)."""
        samples = self.samples.get(name, [])
        if len(samples) < 4:
            return float("nan"), float("nan")
        (t0, c0), (t1, c1) = samples[len(samples) // 4], samples[3 * len(samples) // 4]
        return samples[-1][1], (c1 - c0) / max(t1 - t0, 1e-9)


def _factor(
    duration_s: float,
    bag: Path,
    port: int | None,
    started: Callable[[], None] | None = None,
    cpu: list[_CpuSampler] | None = None,
) -> float:
    """The simulator's achieved factor of one recorded run (with the foxglove node on
    ``port`` if given), on a domain of its own for the whole run; ``started`` is called
    once the graph's process runs; the nodes' CPU use is appended to ``cpu`` if given."""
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
        sampler = _CpuSampler(proc.pid)
        if started is not None:
            started()
        out, err = proc.communicate(timeout=900)
        sampler.stop()
    if cpu is not None:
        cpu.append(sampler)
    match = _DONE.search(out)
    if proc.returncode != 0 or match is None:
        # The nodes' own lines (on stdout, prefixed by their names) say why.
        why = [line for line in (out + err).splitlines() if _FAILURE.search(line)][-3:]
        raise RuntimeError(f"vbi launch failed ({proc.returncode}): {' | '.join(why)}")
    return float(match.group(4))


def _slow_viewer(port: int, stop: threading.Event, counts: dict[str, int]) -> None:
    """Wait until the graph's channels are advertised (the IMU's, then 1 s without a new one:
    nothing is subscribed yet, so only control frames come, at once), subscribe to every one
    (and to any advertised later), then read one frame per 50 ms until ``stop``. Subscribing
    at the first advertisement instead would flood the socket with the first channels' data,
    behind which the later advertisements wait, unread."""
    from tornado.websocket import websocket_connect
    from vbi_ros import names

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
        advertised: dict[int, str] = {}
        subscribed: set[int] = set()

        async def subscribe() -> None:
            new = sorted(set(advertised) - subscribed)
            if new:
                subs = [{"id": channel, "channelId": channel} for channel in new]
                await ws.write_message(json.dumps({"op": "subscribe", "subscriptions": subs}))
                subscribed.update(new)

        while not stop.is_set():
            try:
                frame = await asyncio.wait_for(ws.read_message(), timeout=1.0)
            except TimeoutError:
                if names.IMU in advertised.values():
                    await subscribe()  # 1 s without a new channel once the IMU's is there
                continue
            if frame is None:
                break
            if isinstance(frame, str):
                data = json.loads(frame)
                if data["op"] == "advertise":
                    advertised.update({c["id"]: c["topic"] for c in data["channels"]})
                    if subscribed:
                        await subscribe()
                refused = re.fullmatch(r"Unknown channel ID: (\d+)", data.get("message", ""))
                if data["op"] == "status" and refused is not None:
                    # foxglove-sdk can refuse a subscription sent at once after the
                    # advertisement (see tests/ros/test_foxglove.py's watch): send it again.
                    subscribed.discard(int(refused.group(1)))
                    await asyncio.sleep(0.05)
                    await subscribe()
                continue
            counts["messages"] = counts.get("messages", 0) + 1
            await asyncio.sleep(0.05)
        counts["channels"] = len(subscribed)
        counts["imu"] = int(any(advertised[c] == names.IMU for c in subscribed))
        ws.close()

    asyncio.run(view())


def _spread(values: list[float]) -> str:
    return f"x{statistics.median(values):.2f} (x{min(values):.2f}-x{max(values):.2f})"


def _seconds(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} s ({min(values):.2f}-{max(values):.2f})"


def _load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def main(pairs: int = PAIRS, duration_s: float = DURATION_S) -> int:
    without: list[float] = []
    with_foxglove: list[float] = []
    ratios: list[float] = []
    samplers: list[_CpuSampler] = []
    print(f"start: {_load()} ({os.cpu_count()} CPUs)", flush=True)
    # A first run, not counted: it compiles the kernels if their cache is cold (after an edit
    # of sim_core, a run at x0.2) and warms the page cache.
    with tempfile.TemporaryDirectory(prefix="vbi-bench-foxglove-") as tmp:
        print(f"  warm-up (not counted): x{_factor(1.0, Path(tmp) / 'bag', None):.2f}", flush=True)
    for index in range(pairs):
        # Alternate which goes first, so that a drift of the machine's load favours neither.
        order = (None, _free_port()) if index % 2 == 0 else (_free_port(), None)
        pair: dict[bool, float] = {}
        for port in order:
            with tempfile.TemporaryDirectory(prefix="vbi-bench-foxglove-") as tmp:
                factor = _factor(duration_s, Path(tmp) / "bag", port, cpu=samplers)
            pair[port is not None] = factor
            (without if port is None else with_foxglove).append(factor)
            label = "without foxglove" if port is None else "with --foxglove, no client"
            cpu = ""
            if port is not None:
                total, share = samplers[-1].steady_share("foxglove")
                simulator = samplers[-1].steady_share("simulator")[1]
                cpu = (
                    f" (foxglove node: {total:.2f} s CPU in all, {100 * share:.2f} % of a "
                    f"core in the middle of the run, the simulator's {100 * simulator:.0f} %)"
                )
            print(f"  pair {index + 1}: {label:>26s}: x{factor:.2f}{cpu}", flush=True)
        ratios.append(pair[True] / pair[False])
        print(f"  pair {index + 1}: ratio {ratios[-1]:.3f}", flush=True)
    ratio = statistics.median(ratios)
    print(
        f"graph kph (factor 0, recorder on), {pairs} alternating pairs of {duration_s:g} s "
        f"simulated: without the foxglove node {_spread(without)}, with it and no client "
        f"{_spread(with_foxglove)} (median, min-max); paired ratio median {ratio:.3f} "
        f"({min(ratios):.3f}-{max(ratios):.3f}; target >= 0.90); end: {_load()}",
        flush=True,
    )
    # CPU seconds, which the machine's load inflates far less than wall time: the other nodes'
    # with and without the foxglove node, and the foxglove node's own.
    others: dict[bool, list[float]] = {False: [], True: []}
    own: list[float] = []
    for sampler in samplers:
        totals = sampler.totals()
        served = "foxglove" in totals
        others[served].append(sum(v for k, v in totals.items() if k != "foxglove"))
        if served:
            own.append(totals["foxglove"])
    if others[False] and others[True] and own:
        base = statistics.median(others[False])
        cost = (statistics.median(others[True]) + statistics.median(own)) / base - 1.0
        print(
            f"CPU of the graph's other nodes (start-up included): {_seconds(others[False])} "
            f"without the foxglove node, {_seconds(others[True])} with it; the foxglove node's "
            f"own {_seconds(own)}; the graph's CPU with it {100 * cost:+.1f} % (medians)",
            flush=True,
        )
    idle = [sampler.steady_share("foxglove")[1] for sampler in samplers]
    idle = [share for share in idle if share == share]  # runs with the node (not NaN)
    if idle:
        print(
            f"foxglove node with no client: median {100 * statistics.median(idle):.2f} % of a "
            f"core in the middles of the runs ({100 * min(idle):.2f}-{100 * max(idle):.2f} %)",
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
    viewed = seen.get("messages", 0) > 0 and seen.get("imu", 0) == 1
    if not viewed:
        print("the slow viewer read nothing of the IMU: the check proves nothing", flush=True)
    return 0 if ratio >= 0.9 and not short and complete and viewed else 1


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=PAIRS, help="alternating pairs of runs")
    parser.add_argument("--duration", type=float, default=DURATION_S, help="simulated s")
    options = parser.parse_args()
    if options.pairs < 1 or not options.duration > 0.0:
        parser.error("--pairs must be >= 1 and --duration > 0")
    try:
        sys.exit(main(options.pairs, options.duration))
    except RuntimeError as exc:
        print(f"bench_foxglove: {exc}", file=sys.stderr)
        sys.exit(1)
