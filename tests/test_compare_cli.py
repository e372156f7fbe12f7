"""``vbi compare``: two campaigns' frequencies, their jackknife errors, the shift and its
significance, from synthetic bags of several crossings; bad input as one line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from vbi_ros import conversions, names
from vbi_ros.bag import BagWriter

from tests.test_bag_roundtrip import SENSOR, write_drive_bag
from tests.test_cli import assert_one_line_error, vbi

RATE_HZ = 100.0
SPEED_MPS = 20.0
DECK_M = 200.0  # 10 s on the deck per pass
SETTINGS = {
    "bridge_end_m": DECK_M,
    "segment_s": 4.0,
    "min_window_s": 4.0,
    "window_s": 10.0,
    "hop_s": 2.0,
    "remove_vehicle": "false",
}
ARGS = [arg for key, value in SETTINGS.items() for arg in ("--set", f"{key}={value}")]


def write_campaign_bag(path: Path, tone_hz: float, seed: int, passes: int = 6) -> None:
    """``passes`` crossings of a 200 m deck, each from -20 m to +20 m past its end: a lateral
    tone whose frequency wanders 0.5 % from pass to pass, in noise; IMU and odometry only."""
    rng = np.random.default_rng(seed)
    writer = BagWriter(path)
    writer.add_topic(names.IMU, "sensor_msgs/msg/Imu", offered_qos=[SENSOR])
    writer.add_topic(names.ODOMETRY, "nav_msgs/msg/Odometry", offered_qos=[SENSOR])
    step_ns = round(1e9 / RATE_HZ)
    per_pass = round((DECK_M + 40.0) / SPEED_MPS * RATE_HZ)
    for p in range(passes):
        f_pass = tone_hz * (1.0 + 0.005 * rng.standard_normal())
        phase = rng.uniform(0, 2 * math.pi)
        for i in range(per_pass):
            k = p * per_pass + i
            t_ns = k * step_ns
            lateral = 0.05 * math.sin(2 * math.pi * f_pass * i / RATE_HZ + phase)
            force = (0.0, lateral + 0.02 * rng.normal(), 9.81)
            imu = conversions.imu_message(
                t_ns, force, (0.0, 0.0, 0.0), accel_variance_m2ps4=1e-4, gyro_variance_r2ps2=1e-6
            )
            writer.write(names.IMU, t_ns, serialize_message(imu))
            if i % 2 == 0:
                odom = Odometry()
                odom.header.stamp = conversions.ns_to_time(t_ns)
                odom.header.frame_id = names.MAP_FRAME
                odom.pose.pose.position.x = -20.0 + SPEED_MPS * i / RATE_HZ
                writer.write(names.ODOMETRY, t_ns, serialize_message(odom))
    writer.close()


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("compare")
    out = {}
    for name, tone, seed in (("before", 0.8, 1), ("same", 0.8, 2), ("lower", 0.76, 3)):
        write_campaign_bag(root / name, tone, seed)
        out[name] = root / name
    out["single"] = root / "single"
    write_drive_bag(out["single"])
    return out


def compare(*argv: str) -> dict:
    done = vbi("compare", *argv, *ARGS, "--json", "--quiet")
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    return json.loads(done.stdout)


def test_a_lower_frequency_is_a_significant_change(bags: dict[str, Path]) -> None:
    data = compare(str(bags["before"]), str(bags["lower"]))
    assert data["passes"] == [6, 6] and data["channel"] == "lateral"
    (row,) = [r for r in data["changes"] if abs(r["reference_hz"] - 0.8) < 0.05]
    assert row["before_hz"] == pytest.approx(0.8, rel=0.02)
    assert row["shift_percent"] == pytest.approx(-5.0, abs=1.5)
    assert row["before_se_hz"] > 0 and row["after_se_hz"] > 0
    assert row["significant"] and row["p_value"] < 0.01 and row["error"] is None
    # every row has the same fields, whether compared or not
    assert all(set(r) == set(row) for r in data["changes"])


def test_the_same_frequency_is_no_change(bags: dict[str, Path]) -> None:
    data = compare(str(bags["before"]), str(bags["same"]))
    (row,) = [r for r in data["changes"] if abs(r["reference_hz"] - 0.8) < 0.05]
    assert abs(row["shift_percent"]) < 1.0
    assert not row["significant"]


def test_the_text_output_names_the_verdict(bags: dict[str, Path]) -> None:
    done = vbi("compare", str(bags["before"]), str(bags["lower"]), *ARGS, "--quiet")
    assert done.returncode == 0, done.stderr
    assert "SIGNIFICANT" in done.stdout and "6 passes before and 6 after" in done.stdout


def test_a_bag_of_one_crossing_is_refused(bags: dict[str, Path]) -> None:
    done = vbi("compare", str(bags["before"]), str(bags["single"]), *ARGS, "--quiet")
    assert_one_line_error(done, "single", "two or more")


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [(["--window", "1.5"], "--window"), (["--level", "0"], "--level")],
)
def test_bad_options_are_one_line(bags: dict[str, Path], extra: list[str], fragment: str) -> None:
    done = vbi("compare", str(bags["before"]), str(bags["same"]), *extra)
    assert_one_line_error(done, fragment)


def test_a_missing_bag_is_one_line(bags: dict[str, Path], tmp_path: Path) -> None:
    done = vbi("compare", str(bags["before"]), str(tmp_path / "nothing"), *ARGS)
    assert_one_line_error(done, "nothing")
