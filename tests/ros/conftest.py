"""Helpers of the ROS tests: processes whose output is watched line by line."""

from __future__ import annotations

import signal
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from tests.conftest import REPO, start_process

WAIT_S = 60.0  # a failure timeout only: the tests' conditions are what is asserted


class Watched:
    """A process whose output lines are collected by threads, to wait on them."""

    def __init__(self, args: list[str], env: dict[str, str]) -> None:
        self.proc = start_process(args, env, cwd=REPO)
        self.lines: list[str] = []
        self._cond = threading.Condition()
        self._threads = [
            threading.Thread(target=self._pump, args=(stream,), daemon=True)
            for stream in (self.proc.stdout, self.proc.stderr)
        ]
        for thread in self._threads:
            thread.start()

    def _pump(self, stream: object) -> None:
        for line in iter(stream.readline, ""):  # type: ignore[attr-defined]
            with self._cond:
                self.lines.append(line.rstrip("\n"))
                self._cond.notify_all()

    def wait_for(self, predicate: Callable[[str], bool], what: str) -> str:
        """The first line for which ``predicate`` holds (fails after WAIT_S)."""
        deadline = time.monotonic() + WAIT_S
        with self._cond:
            while True:
                for line in self.lines:
                    if predicate(line):
                        return line
                left = deadline - time.monotonic()
                if left <= 0 or (self.proc.poll() is not None and not self._alive()):
                    pytest.fail(f"never saw {what}; output:\n" + "\n".join(self.lines[-30:]))
                self._cond.wait(min(left, 0.5))

    def _alive(self) -> bool:
        return any(t.is_alive() for t in self._threads)

    def exit_code(self, what: str) -> int:
        """The code of a process that ends by itself (fails after WAIT_S, then stops it)."""
        try:
            self.proc.wait(timeout=WAIT_S)
        except subprocess.TimeoutExpired:
            self.stop()
            pytest.fail(f"{what} did not end by itself; output:\n" + "\n".join(self.lines[-30:]))
        for thread in self._threads:
            thread.join(timeout=5.0)
        return int(self.proc.returncode)

    def stop(self, first: signal.Signals = signal.SIGINT, grace_s: float = 10.0) -> int:
        """End the process by its PID: ``first``, then SIGTERM, then SIGKILL."""
        for sig in (first, signal.SIGTERM, signal.SIGKILL):
            if self.proc.poll() is not None:
                break
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                continue
        for thread in self._threads:
            thread.join(timeout=5.0)
        return int(self.proc.returncode)


@pytest.fixture
def spawn(ros_env: dict[str, str]) -> Iterator[Callable[[list[str]], Watched]]:
    """Start watched processes in the test's ROS domain; stop those left at teardown."""
    started: list[Watched] = []

    def start(args: list[str]) -> Watched:
        started.append(Watched(args, ros_env))
        return started[-1]

    yield start
    for proc in reversed(started):
        proc.stop()


def rosbags_counts(bag: Path) -> dict[str, int]:
    """Messages per topic as rosbags' AnyReader yields them."""
    from rosbags.highlevel import AnyReader

    seen: dict[str, int] = {}
    with AnyReader([bag]) as reader:
        for connection, _t, _raw in reader.messages():
            seen[connection.topic] = seen.get(connection.topic, 0) + 1
    return seen


def mcap_counts(bag: Path) -> dict[str, int]:
    """Messages per topic as the mcap library reads the bag's file(s)."""
    from mcap.reader import make_reader

    seen: dict[str, int] = {}
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as stream:
            for _schema, channel, _message in make_reader(stream).iter_messages():
                seen[channel.topic] = seen.get(channel.topic, 0) + 1
    return seen


def reader_counts(bag: Path) -> dict[str, int]:
    """Messages per topic as ``vbi info`` counts them (the project's BagReader)."""
    from vbi_ros.bag import BagReader

    return {topic: info.count for topic, info in BagReader(bag).topics.items()}
