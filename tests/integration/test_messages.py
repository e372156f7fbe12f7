"""Every custom message crosses a process boundary intact (real DDS, two processes)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import start_process, stop_process

PEER = Path(__file__).with_name("message_peer.py")

pytestmark = pytest.mark.ros


def test_custom_messages_round_trip_between_processes(ros_env: dict[str, str]) -> None:
    sys.path.insert(0, str(PEER.parent))
    import message_peer

    publisher = start_process([str(PEER), "publish"], ros_env)
    try:
        receiver = subprocess.run(
            [sys.executable, str(PEER), "receive", "30"],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    finally:
        _, pub_err = stop_process(publisher)
    assert receiver.returncode == 0, receiver.stderr + pub_err
    got = json.loads(receiver.stdout.strip().splitlines()[-1])
    expected = json.loads(json.dumps(message_peer.as_plain(message_peer.samples())))
    assert got == expected
    assert publisher.returncode is not None
