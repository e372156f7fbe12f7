"""A recording replays to the live result: the live estimator, ``vbi identify`` on its bag, and
a fresh estimator fed by ``vbi play`` all give the same estimates."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from vbi_ros import names
from vbi_ros.bag import BagReader
from vbi_ros.bag.recover import canonical_copy

from tests.conftest import REPO, run_to_end, start_process, stop_process

SAMPLE_BAG = REPO / "bags" / "kph_72kmh_crosswind"
RECORDED_OUTPUTS = (names.LATERAL_FREQUENCIES, names.SPECTRUM, names.DIAGNOSTICS)


def _recorded_estimates(bag: Path) -> list[tuple[int, bool, list[float]]]:
    """(window end ns, final, peak frequencies) of the bag's estimator messages."""
    reader = BagReader(bag)
    decode = reader.decoder()
    out = []
    for raw in reader.messages(topics=[names.LATERAL_FREQUENCIES]):
        msg = decode(raw)
        end_ns = msg.window_end.sec * 1_000_000_000 + msg.window_end.nanosec
        out.append((end_ns, msg.method.endswith("-final"), [p.frequency_hz for p in msg.peaks]))
    return out


def _vbi(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "vbi_ros.cli.main", *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def _identify(bag: Path) -> dict:
    done = _vbi("identify", str(bag), "--json")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def _final_peaks(report: dict) -> list[float]:
    return [p["frequency_hz"] for p in report["finals"][-1]["peaks"]]


def test_the_sample_bag_identifies_to_its_recorded_live_estimates() -> None:
    recorded = _recorded_estimates(SAMPLE_BAG)
    assert recorded and recorded[-1][1], "the sample bag holds a final estimate"
    report = _identify(SAMPLE_BAG)
    assert report["estimates"] == len(recorded)
    assert _final_peaks(report) == recorded[-1][2]


def test_the_sample_bag_is_canonical(tmp_path: Path) -> None:
    """``make bag``'s last step is idempotent: its output is already in canonical form."""
    copy = tmp_path / SAMPLE_BAG.name
    canonical_copy(SAMPLE_BAG, copy)
    for name in ("metadata.yaml", f"{SAMPLE_BAG.name}_0.mcap"):
        assert (copy / name).read_bytes() == (SAMPLE_BAG / name).read_bytes(), name


@pytest.mark.slow
def test_live_equals_identify_equals_replay(ros_env: dict[str, str], tmp_path: Path) -> None:
    bag = tmp_path / "run"
    status, out, err = run_to_end(
        [
            "-m",
            "vbi_ros.cli.main",
            "launch",
            "--preset",
            "kph",
            "--real-time-factor",
            "0",
            "--record",
            str(bag),
            "--json",
        ],
        ros_env,
    )
    assert status == 0, err[-3000:]
    live_peaks = [
        p["frequency_hz"] for p in json.loads(out)["estimate"]["final_estimates"][-1]["peaks"]
    ]
    assert _final_peaks(_identify(bag)) == live_peaks

    # A fresh estimator, alone in its graph, fed by the player at ten times real time.
    assert _replayed_final_peaks(bag, 10.0, ros_env) == live_peaks


@pytest.mark.slow
@pytest.mark.parametrize("rate", [1.0, 10.0])
def test_the_sample_bag_replays_to_the_same_estimate_at_any_rate(
    ros_env: dict[str, str], rate: float
) -> None:
    recorded = _recorded_estimates(SAMPLE_BAG)
    assert _replayed_final_peaks(SAMPLE_BAG, rate, ros_env) == recorded[-1][2]


def _replayed_final_peaks(bag: Path, rate: float, env: dict[str, str]) -> list[float]:
    """Final peaks of a fresh ``vbi launch --nodes estimator`` fed by ``vbi play``."""
    estimator = start_process(
        ["-m", "vbi_ros.cli.main", "launch", "--preset", "kph", "--nodes", "estimator", "--json"],
        env,
    )
    try:
        play = _vbi(
            "play",
            str(bag),
            "--rate",
            str(rate),
            "--exclude-topics",
            *RECORDED_OUTPUTS,
            "--wait-for",
            names.IMU,
            names.ODOMETRY,
            names.VEHICLE_ANEMOMETER,
            env=env,
        )
        assert play.returncode == 0, play.stderr[-3000:]
        time.sleep(2.0)  # the last samples reach the estimator
        estimator.send_signal(signal.SIGINT)
        out, _ = estimator.communicate(timeout=60)
    finally:
        if estimator.poll() is None:
            stop_process(estimator)
    replay = json.loads(out)["estimate"]
    return [p["frequency_hz"] for p in replay["final_estimates"][-1]["peaks"]]
