"""``vbi play`` as a real process: an estimator node fed by it gives what ``vbi identify``
gives offline, at any rate; topic and time selection; looping with /clock."""

from __future__ import annotations

import itertools
import json
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from vbi_ros import names
from vbi_ros.bag import BagReader
from vbi_ros.bag.identify import identify
from vbi_ros.cli.identify import estimator_config

from sim_core import scenario as scenario_module
from tests.conftest import REPO, start_process, stop_process
from tests.ros.conftest import Watched
from tests.ros.test_recorder import counts_in
from tests.test_bag_roundtrip import ESTIMATOR, write_drive_bag
from tests.test_cli import VBI

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def drive_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("play") / "drive"
    write_drive_bag(path)
    return path


def play(env: dict[str, str], *args: str) -> dict[str, object]:
    done = subprocess.run(
        [VBI, "play", *args, "--json", "--quiet"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        cwd=REPO,
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    return json.loads(done.stdout)


Spawn = Callable[[list[str]], Watched]


def recorder(spawn: Spawn, bag: Path, topics: list[str]) -> Watched:
    """A recorder of ``topics``, returned once it subscribes to all of them."""
    listed = ",".join(topics)
    proc = spawn(
        [
            "-m",
            "vbi_ros.nodes.recorder_node",
            "--ros-args",
            "-p",
            f"output:={bag}",
            "-p",
            f"topics:=[{listed}]",
            "-p",
            "status_period_s:=0.1",
            "-p",
            "flush_period_s:=0.1",
        ]
    )
    for topic in topics:
        proc.wait_for(lambda line, t=topic: f"recording {t} " in line, f"recording {topic}")
    return proc


@pytest.mark.parametrize(
    ("rate", "channel"),
    [(10.0, "lateral"), (10.0, "vertical"), pytest.param(1.0, "lateral", marks=pytest.mark.slow)],
)
def test_the_node_fed_by_play_gives_what_identify_gives(
    ros_env: dict[str, str],
    spawn: Spawn,
    tmp_path: Path,
    drive_bag: Path,
    rate: float,
    channel: str,
) -> None:
    """Also for the vertical channel: the node takes that channel's defaults
    (``EstimatorConfig.vertical``, the car's bounce and pitch removed, the road cancelled)
    and publishes on its own topic."""
    # The drive bag's 2.5 s on its short deck resolve 1 Hz: the vertical band is widened.
    settings = {**ESTIMATOR, **({"band_high_hz": 2.0} if channel == "vertical" else {})}
    config = estimator_config(
        scenario_module.preset("kph"), [f"{k}={v}" for k, v in settings.items()], channel
    )
    assert config.channel == channel
    offline = identify(
        BagReader(drive_bag), config, scenario=scenario_module.preset("kph")
    ).estimates
    assert len(offline) >= 3 and offline[-1].final
    assert any(e.peaks for e in offline)
    params = [
        arg
        for key, value in {**settings, "channel": channel}.items()
        for arg in ("-p", f"{key}:={value}")
    ]
    estimator = spawn(["-m", "vbi_ros.nodes.estimator_node", "--ros-args", *params])
    topic = names.LATERAL_FREQUENCIES if channel == "lateral" else names.VERTICAL_FREQUENCIES
    out = tmp_path / "estimates"
    listener = recorder(spawn, out, [topic])
    result = play(
        ros_env, str(drive_bag), "--rate", str(rate), "--wait-for", names.IMU, names.ODOMETRY
    )
    assert result["published"][names.IMU] == 450
    listener.wait_for(
        lambda line: counts_in(line).get(topic) == len(offline),
        f"{len(offline)} estimates recorded",
    )
    assert listener.stop() == 0
    assert estimator.stop() == 0
    reader = BagReader(out)
    decode = reader.decoder()
    live = [decode(m) for m in reader.messages(topics=[topic])]
    assert {m.channel for m in live} == {channel}
    assert [m.method.endswith("-final") for m in live] == [e.final for e in offline]
    for msg, estimate in zip(live, offline, strict=True):
        end_ns = msg.window_end.sec * 1_000_000_000 + msg.window_end.nanosec
        assert end_ns == estimate.window_end_ns
        assert [p.frequency_hz for p in msg.peaks] == [p.frequency_hz for p in estimate.peaks]


def test_topic_and_time_selection(ros_env: dict[str, str], drive_bag: Path) -> None:
    result = play(
        ros_env,
        str(drive_bag),
        "--rate",
        "50",
        "--topics",
        names.ODOMETRY,
        names.BRIDGE_MODES,
        "--exclude-topics",
        names.BRIDGE_MODES,
        "--start-offset",
        "1",
        "--duration",
        "1",
    )
    # Odometry at 100 Hz, log times in [1, 2) s: exactly 100 messages; /clock is the player's.
    assert result["published"] == {names.ODOMETRY: 100}
    assert result["passes"] == 1 and not result["interrupted"]


def test_loop_replays_until_interrupted_and_the_clock_jumps_back(
    spawn: Spawn, tmp_path: Path, drive_bag: Path
) -> None:
    out = tmp_path / "looped"
    player = spawn(
        [
            "-m",
            "vbi_ros.cli.main",
            "play",
            str(drive_bag),
            "--rate",
            "20",
            "--loop",
            "--wait-for",
            names.ODOMETRY,
            "--json",
            "--quiet",
        ]
    )
    listener = recorder(spawn, out, [names.ODOMETRY, names.CLOCK])
    listener.wait_for(
        lambda line: counts_in(line).get(names.ODOMETRY, 0) > 450, "a second pass recorded"
    )
    assert player.stop(signal.SIGINT) == 0
    assert listener.stop() == 0
    result = json.loads(next(line for line in player.lines if line.startswith("{")))
    assert result["interrupted"] and result["passes"] >= 1
    # In the order received (log times follow /clock, so they jump back too).
    with next(out.glob("*.mcap")).open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        clock_ns = [
            msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
            for *_rest, msg in reader.iter_decoded_messages(
                topics=[names.CLOCK], log_time_order=False
            )
        ]
    assert max(clock_ns) <= 4_490_000_000  # never past the bag's last message
    assert any(b < a for a, b in itertools.pairwise(clock_ns))


UNPAUSE = """
import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

rclpy.init()
node = rclpy.create_node("unpause")
client = AsyncParameterClient(node, "player")
assert client.wait_for_services(timeout_sec=30.0)
future = client.set_parameters([Parameter("paused", value=False)])
rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
print("unpaused", all(r.successful for r in future.result().results), flush=True)
"""


def test_start_paused_waits_for_the_paused_parameter(
    spawn: Spawn, tmp_path: Path, drive_bag: Path
) -> None:
    out = tmp_path / "paused"
    player = spawn(
        [
            "-m",
            "vbi_ros.cli.main",
            "play",
            str(drive_bag),
            "--rate",
            "20",
            "--start-paused",
            "--topics",
            names.ODOMETRY,
            "--wait-for",
            names.ODOMETRY,
            "--json",
            "--quiet",
        ]
    )
    listener = recorder(spawn, out, [names.ODOMETRY])
    assert player.proc.poll() is None
    spawn(["-c", UNPAUSE]).wait_for(lambda line: line == "unpaused True", "the parameter set")
    listener.wait_for(
        lambda line: counts_in(line).get(names.ODOMETRY) == 450, "the whole bag recorded"
    )
    assert player.proc.wait(timeout=60) == 0  # it ends by itself at the end of the bag
    player.stop()
    result = json.loads(next(line for line in player.lines if line.startswith("{")))
    assert result == {
        "bag": str(drive_bag),
        "rate": 20.0,
        "passes": 1,
        "interrupted": False,
        "published": {names.ODOMETRY: 450},
        "skipped": {},
    }


PAUSE_SERVICE = """
import sys
import rclpy
from std_srvs.srv import SetBool

rclpy.init()
node = rclpy.create_node("pauser")
client = node.create_client(SetBool, "/player/pause")
assert client.wait_for_service(timeout_sec=30.0)
future = client.call_async(SetBool.Request(data=sys.argv[1] == "true"))
rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
print("answer", future.result().success, future.result().message, flush=True)
"""


def test_the_pause_service_and_the_keyboard_pause_resume_and_quit(
    ros_env: dict[str, str], spawn: Spawn, drive_bag: Path
) -> None:
    """``~/pause`` (SetBool) releases a player started paused; with ``--interactive``, lines
    on a non-terminal stdin pause it again (``p``) and quit it (``q``) before the bag's end."""
    player = start_process(
        [
            *("-m", "vbi_ros.cli.main", "play", str(drive_bag), "--topics", names.ODOMETRY),
            *("--start-paused", "--interactive", "--json"),
        ],
        ros_env,
        cwd=REPO,
        stdin=subprocess.PIPE,
    )
    try:
        pauser = spawn(["-c", PAUSE_SERVICE, "false"])
        pauser.wait_for(lambda line: line.startswith("answer"), "the service's answer")
        assert pauser.lines[-1] == "answer True playing (was paused)"
        assert player.stdin is not None
        time.sleep(0.5)  # about 50 odometry messages of the 450 at rate 1
        player.stdin.write("p\nq\n")
        player.stdin.flush()
        out, err = player.communicate(timeout=60)
    finally:
        stop_process(player)
    assert player.returncode == 0, err
    assert "keys: space or p pauses and resumes, q quits\npaused\n" in err, err
    result = json.loads(out)
    assert result["interrupted"] and 0 < result["published"][names.ODOMETRY] < 450, result
