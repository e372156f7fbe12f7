"""``vbi simulate`` and ``vbi plot simulate`` through the command frame (no ROS)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from vbi_ros.cli.main import main

KEYS = {
    "t_s",
    "x_m",
    "on_bridge",
    "acc_lateral_mps2",
    "acc_vertical_mps2",
    "imu_specific_force_mps2",
    "imu_angular_velocity_rps",
    "imu_stamp_ns",
    "imu_received",
    "yaw_rad",
    "steer_rad",
    "lateral_offset_m",
    "pass_index",
    "car_speed_mps",
    "anemometer_t_s",
    "anemometer_mps",
    "deck_lateral_m",
    "deck_vertical_m",
}


def test_yang2004_writes_the_documented_npz_and_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "--preset", "yang2004", "--out", str(out), "--json", "--quiet"]) == 0
    data = json.loads(capsys.readouterr().out)
    with np.load(out / "vehicle.npz") as npz:
        assert set(npz.files) == KEYS | {"u_vehicle_m", "u_contact_m"}
        k = npz["t_s"].size
        assert k == 501 and npz["imu_specific_force_mps2"].shape == (k, 3)
        assert npz["on_bridge"].dtype == np.bool_ and npz["on_bridge"].all()
        assert np.median(npz["imu_specific_force_mps2"][:, 2]) == pytest.approx(9.81, abs=0.3)
        assert npz["u_vehicle_m"].min() == pytest.approx(-1.33e-3, rel=0.02)
    assert data["steps"] == 2500 and data["iterations"]["max"] <= 4
    assert data["vertical"]["model_hz"][0] == pytest.approx(2.084, abs=1e-3)
    assert data["vertical"]["peaks"][0]["frequency_hz"] == pytest.approx(2.13, abs=0.05)
    assert data["lateral"]["peaks"] == []  # the sprung mass has no lateral DOF
    # 2.5 s on the deck, under the estimator's 10 s minimum; no sway DOF to remove.
    assert data["estimator"] == {
        "name": "estimator",
        "channel": "lateral",
        "method": "welch",
        "finals": [],
        "final": None,
        "wind_compensated": False,
        "identification": {"identified": [], "unmatched": [], "tentative": []},
    }


def test_kph_short_run_starts_on_the_approach(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "kph"
    status = main(
        ["simulate", "--preset", "kph", "--duration", "1", "--out", str(out), "--json", "--quiet"]
    )
    assert status == 0
    data = json.loads(capsys.readouterr().out)
    with np.load(out / "vehicle.npz") as npz:
        assert set(npz.files) == KEYS
        assert npz["x_m"][0] == -100.0 and not npz["on_bridge"].any()
        assert npz["t_s"].size == 201
    assert "lateral" not in data and data["n_traffic_vehicles"] > 0


def test_text_summary_and_progress(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--preset", "yang2004", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "vertical peaks in" in captured.out and "vehicle.npz" in captured.out
    assert "simulated s" in captured.err and "100.0 %" in captured.err


@pytest.mark.parametrize(
    ("args", "fragment"),
    [(["--duration", "-1"], "--duration"), (["--duration", "nan"], "--duration")],
)
def test_bad_input_is_one_line(
    args: list[str], fragment: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["simulate", "--preset", "yang2004", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0]


def test_out_must_be_a_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = tmp_path / "file"
    file.write_text("x")
    assert main(["simulate", "--preset", "yang2004", "--out", str(file)]) == 2
    assert "not a directory" in capsys.readouterr().err


def test_plot_simulate_draws_a_png(tmp_path: Path) -> None:
    out = tmp_path / "simulate.png"
    assert main(["plot", "simulate", "--preset", "yang2004", "--out", str(out), "--quiet"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_kph_crossing_reports_the_estimator_with_the_car_removed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The JSON's ``estimator`` is the node's estimate of the record: welch windows over the
    crossing with the car removed, its peaks against the lateral modes."""
    assert main(["simulate", "--preset", "kph", "--out", str(tmp_path), "--json", "--quiet"]) == 0
    estimator = json.loads(capsys.readouterr().out)["estimator"]
    assert estimator["method"] == "welch, car removed"
    final = estimator["final"]
    assert final == estimator["finals"][-1] and len(estimator["finals"]) == 1
    assert final["passes_combined"] == 1 and final["windows_combined"] >= 3
    identification = estimator["identification"]
    claimed = identification["identified"] + identification["unmatched"]
    assert len(claimed) + len(identification["tentative"]) == len(final["peaks"]) >= 1
    confirmed = sorted(p["frequency_hz"] for p in final["peaks"] if p["confirmed"])
    assert sorted(row["peak_hz"] for row in claimed) == confirmed
    # An identified mode is a confirmed peak with a lateral mode within 5 %, and only it
    # carries an error (how close it comes on one seed is no claim: the estimator's accuracy
    # is its Monte Carlo's, over seeds); a tentative peak has none.
    for row in identification["identified"]:
        assert row["kind"] == "lateral" and row["mode_label"].startswith("L")
        assert abs(row["error_percent"]) <= 5.0
        assert row["error_percent"] == pytest.approx(
            100.0 * (row["peak_hz"] - row["mode_hz"]) / row["mode_hz"]
        )
    assert all(set(row) == {"peak_hz", "snr_db"} for row in identification["tentative"])
