"""The live node graph: real processes started by ``vbi launch``, each test on its own domain."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from sim_core import scenario as scenario_module
from sim_core.geodesy import KPH_DATUM, geodetic_to_map
from sim_core.vbi.simulate import run_crossing
from tests.conftest import REPO, node_children, run_to_end, start_process, stop_process

pytestmark = pytest.mark.ros

G_MPS2 = 9.80665


def _params_file(tmp_path: Path) -> Path:
    """The simulator also waits for the test listener: on IMU and odometry (estimator and
    listener), GNSS (listener) and /clock (wind node and listener)."""
    path = tmp_path / "params.yaml"
    path.write_text(
        "simulator:\n  ros__parameters:\n    min_imu_subscribers: 2\n"
        "    min_gnss_subscribers: 1\n    min_clock_subscribers: 2\n",
        encoding="utf-8",
    )
    return path


def _streams(
    ros_env: dict[str, str],
    tmp_path: Path,
    source: list[str],
    duration_s: float,
    count: int | None = None,
) -> dict[str, np.ndarray]:
    """What the test listener heard of a ``vbi launch`` (factor 0) of ``source``
    (``--preset NAME`` or ``--scenario FILE``) for ``duration_s``, ``count`` IMU samples
    (default: every 200 Hz instant); the graph must end by itself with every node's exit
    code 0."""
    out = tmp_path / "streams.npz"
    instants = round(duration_s * 200.0) + 1
    count = instants if count is None else count
    listener = start_process(
        ["-m", "tests.ros.fake_nodes.listener", str(out), str(count), str(instants)], ros_env
    )
    launch = start_process(
        [
            *("-m", "vbi_ros.cli.main", "launch", *source),
            *("--real-time-factor", "0", "--duration", str(duration_s)),
            *("--params", str(_params_file(tmp_path)), "--json"),
        ],
        ros_env,
    )
    try:
        launch_out, launch_err = launch.communicate(timeout=240)
    finally:
        if launch.poll() is None:
            stop_process(launch)
        with contextlib.suppress(subprocess.TimeoutExpired):
            listener.wait(timeout=60)  # it ends by itself once it has every IMU sample
        listener_out, listener_err = stop_process(listener)
    assert launch.returncode == 0, launch_out + launch_err
    summary = json.loads(launch_out)
    assert summary["reason"] == "simulator finished"
    # The simulator ended by itself; wind and estimator ended cleanly on SIGINT.
    assert summary["exit_codes"] == {"wind": 0, "simulator": 0, "estimator": 0}, launch_err
    assert "did not stop" not in launch_err
    assert out.exists(), listener_out + listener_err
    return dict(np.load(out))


def test_graph_streams_equal_the_offline_run(ros_env: dict[str, str], tmp_path: Path) -> None:
    """The IMU samples the driver delivers (field sensors: its stamps, its gaps), gravity at
    rest, continuous odometry, GNSS on the datum, every IMU sample equal to ``vbi
    simulate``'s for the same seed, and ``/clock`` at every true sample time."""
    duration_s = 4.0
    count = round(duration_s * 200.0) + 1
    # gaps ten times as often as the default, so that these 4 s hold some
    scenario_file = tmp_path / "gaps.toml"
    scenario_file.write_text(
        'preset = "kph"\n[sensors]\ndropout_probability = 0.005\n', encoding="utf-8"
    )
    offline = run_crossing(scenario_module.load(scenario_file), duration_s=duration_s)
    got_imu = offline.imu_received
    assert 0 < np.sum(~got_imu) < 200
    got = _streams(
        ros_env, tmp_path, ["--scenario", str(scenario_file)], duration_s, int(got_imu.sum())
    )

    rate_hz = 200.0
    step_ns = round(1e9 / rate_hz)
    np.testing.assert_array_equal(got["imu_t_ns"], offline.imu_stamp_ns[got_imu])
    np.testing.assert_array_equal(got["clock_t_ns"], np.arange(count) * step_ns)
    assert int(got["clock_publishers"]) == 1  # the simulator is the only /clock source
    # At rest on the approach (static equilibrium at t = 0): specific force z reads +g, to
    # within the part's turn-on bias and scale error (3 sigma).
    part = scenario_module.preset("kph").imu.parameters()
    budget = 3.0 * np.hypot(part.accel_bias_sigma_mps2, part.accel_scale_sigma * G_MPS2)
    assert abs(np.mean(got["imu_force"][:100, 2]) - G_MPS2) < budget

    np.testing.assert_array_equal(got["imu_force"], offline.imu_specific_force_mps2[got_imu])
    np.testing.assert_array_equal(got["imu_rate"], offline.imu_angular_velocity_rps[got_imu])

    # Odometry every 4th IMU sample, continuous at the car's speed, on the offline stations.
    odom_t = got["odom_t_ns"]
    np.testing.assert_array_equal(odom_t, np.arange(0, count, 4) * step_ns)
    x = got["odom_xyz"][:, 0]
    np.testing.assert_allclose(np.diff(x), 20.0 * 4 / rate_hz, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(x, offline.x_m[::4])

    # GNSS at 10 Hz, stamped a latency after its epochs: WGS84 fixes that map back onto the
    # odometry of their epochs within the RTK receiver's error (about 1 cm).
    gnss_t = got["gnss_t_ns"]
    latency_ns = round(scenario_module.load(scenario_file).sensors.gnss_latency_s * 1e9)
    epochs = np.arange(0, count, 20) * step_ns
    np.testing.assert_array_equal(gnss_t, epochs + latency_ns)
    back = geodetic_to_map(got["gnss_lla"], KPH_DATUM)
    truth = got["odom_xyz"][np.searchsorted(odom_t, epochs)]
    assert np.max(np.abs(back[:, :2] - truth[:, :2])) < 0.1
    assert np.std(back[:, 0] - truth[:, 0]) > 1e-3  # the noise is there


def test_a_driven_car_streams_equal_the_offline_run(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """A scenario file with a driver (sim_core.vehicle.driver): the node graph carries the
    drive, the odometry's stations and the IMU equal the offline run's, and the car does not
    hold a constant speed."""
    scenario_file = tmp_path / "driven.toml"
    scenario_file.write_text(
        'preset = "kph"\n[test_car]\nstart_x_m = -400.0\n'
        "[driver]\nenabled = true\nstop_and_go = true\n",
        encoding="utf-8",
    )
    duration_s = 4.0
    offline = run_crossing(scenario_module.load(scenario_file), duration_s=duration_s)
    got_imu = offline.imu_received
    got = _streams(
        ros_env, tmp_path, ["--scenario", str(scenario_file)], duration_s, int(got_imu.sum())
    )
    np.testing.assert_array_equal(got["imu_force"], offline.imu_specific_force_mps2[got_imu])
    x = got["odom_xyz"][:, 0]
    np.testing.assert_array_equal(x, offline.x_m[::4])
    steps = np.diff(x)
    assert steps.max() - steps.min() > 1e-3  # +-10 % about 0.4 m per 20 ms: not a metronome


def test_killing_the_wind_node_stops_the_graph(ros_env: dict[str, str]) -> None:
    launch = start_process(
        [
            "-m",
            "vbi_ros.cli.main",
            "launch",
            "--preset",
            "kph",
            "--real-time-factor",
            "1",
            "--duration",
            "120",
            "--grace",
            "3",
        ],
        ros_env,
    )
    try:
        deadline = time.monotonic() + 60
        wind: list[int] = []
        while not wind and time.monotonic() < deadline and launch.poll() is None:
            time.sleep(0.2)
            nodes = node_children(launch.pid)
            wind = [pid for pid, module in nodes.items() if module.endswith(".wind_node")]
        assert wind, "the wind node never started"
        time.sleep(3.0)
        os.kill(wind[0], signal.SIGKILL)
        out, err = launch.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        stop_process(launch)
        raise
    assert launch.returncode not in (0, None)
    assert "node 'wind' exited" in err, out + err
    # Nothing of the graph is left behind.
    assert not node_children(launch.pid)


@pytest.mark.slow
def _full_crossing(ros_env: dict[str, str], *options: str) -> dict:
    """``vbi launch`` of one KPH crossing as fast as possible (plus ``options``): its JSON."""
    status, out, err = run_to_end(
        [
            "-m",
            "vbi_ros.cli.main",
            "launch",
            "--preset",
            "kph",
            "--real-time-factor",
            "0",
            *options,
            "--json",
        ],
        ros_env,
    )
    assert status == 0, err[-3000:]
    return json.loads(out)


def test_full_kph_crossing_gives_the_offline_estimate(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """The whole KPH crossing through the live graph: the lateral estimator node's final
    estimate is the offline estimator's for the same scenario and seed, peak for peak.
    Which of its peaks are the bridge's (L2 stands in the deck's motion under the car, see
    ``test_vbi_kph.py``, but not yet above the car's own response) is the estimator's
    Monte Carlo's to say, over many seeds (``benchmarks/bench_estimator_quality.py``)."""
    from sim_core.vbi.simulate import default_estimator_config, estimate_crossing

    data = _full_crossing(ros_env)
    assert data["exit_codes"]["estimator"] == 0
    live = data["estimate"]["final_estimates"][-1]["peaks"]
    scenario = scenario_module.preset("kph")
    result = run_crossing(scenario)
    config = default_estimator_config(result, scenario)
    (final,) = [e for e in estimate_crossing(result, scenario, config) if e.final]
    assert [p["frequency_hz"] for p in live] == pytest.approx(
        [p.frequency_hz for p in final.peaks], rel=1e-9
    )
    assert [p["confirmed"] for p in live] == [p.confirmed for p in final.peaks]


def test_the_vertical_estimator_runs_beside_the_lateral_one(ros_env: dict[str, str]) -> None:
    """``vbi launch --vertical``: a second estimator node on the vertical channel publishes
    what the offline estimator gives for the same crossing, with the bridge's modes.

    How near one crossing's peaks come to V1 and V2 is the Monte Carlo's to say
    (``benchmarks/bench_estimator_channels.py --channel vertical``), not one seed's: on the
    refitted KPH model one crossing's final vertical estimate has both within 10 % in 6 of
    seeds 1-20 (median errors V1 9.1 %, V2 10.7 %). On seed 1 it gives 0.211 and 0.420 Hz
    (V1 0.280, V2 0.543 Hz) because the deck's own vertical motion under the car does not
    peak at V2 on that crossing: averaged as the estimator averages (24 s Hann windows),
    the ground truth peaks at 0.214, 0.344, 0.464 and 0.615 Hz in the band, and its
    amplitude at 0.54 Hz is a seventh of that at 0.615 Hz (a moving observer sees a mode
    as the sidebands f +- v/2L of its shape)."""
    from sim_core.identify.tracker import EstimatorConfig
    from sim_core.vbi.simulate import estimate_crossing

    data = _full_crossing(ros_env, "--vertical")
    assert data["exit_codes"] == {
        "wind": 0,
        "simulator": 0,
        "estimator": 0,
        "estimator_vertical": 0,
    }
    vertical = data["vertical_estimate"]
    assert vertical["channel"] == "vertical" and data["estimate"]["channel"] == "lateral"
    live = sorted(p["frequency_hz"] for p in vertical["final_estimates"][-1]["peaks"])
    scenario = scenario_module.preset("kph")
    result = run_crossing(scenario)
    config = EstimatorConfig.vertical(bridge_end_m=result.deck_length_m)
    (final,) = [e for e in estimate_crossing(result, scenario, config) if e.final]
    assert live == pytest.approx([p.frequency_hz for p in final.peaks], rel=1e-9)
    assert len(live) == config.peak_count
    assert all(config.band_low_hz <= f <= config.band_high_hz for f in live)
    modes = sorted(m["frequency_hz"] for m in vertical["modes"] if m["kind"] == "vertical")
    truth = sorted(
        f
        for f, kind in zip(result.modal_frequencies_hz, result.modal_kinds, strict=True)
        if kind == "vertical"
    )
    assert modes[:2] == pytest.approx(truth[:2], rel=1e-6)


def test_a_simulator_without_wind_fails_with_a_clear_message(ros_env: dict[str, str]) -> None:
    status, out, err = run_to_end(
        ["-m", "vbi_ros.nodes.simulator_node", "--ros-args", "-p", "start_timeout_s:=2.0"],
        ros_env,
        timeout_s=120,
    )
    assert status == 1, out + err
    assert "no sample on /wind/field within 2 s: is the wind node running?" in err
    assert "Traceback" not in err


def test_a_bad_parameter_is_one_line_and_status_2(ros_env: dict[str, str]) -> None:
    status, _, err = run_to_end(
        ["-m", "vbi_ros.nodes.simulator_node", "--ros-args", "-p", "real_time_factor:=-2.0"],
        ros_env,
        timeout_s=120,
    )
    assert status == 2, err
    assert "real_time_factor" in err and "Traceback" not in err


def test_the_shipped_launch_file_runs_the_graph(ros_env: dict[str, str]) -> None:
    launch_file = REPO / "ros2_pkgs" / "vbi_ros" / "launch" / "kph_graph.launch.yaml"
    status, out, err = run_to_end(
        [
            "-m",
            "vbi_ros.cli.main",
            "launch",
            "--launch",
            str(launch_file),
            "--real-time-factor",
            "0",
            "--duration",
            "2",
            "--json",
        ],
        ros_env,
    )
    assert status == 0, err[-3000:]
    summary = json.loads(out)
    assert summary["reason"] == "simulator finished"
    assert summary["exit_codes"] == {"wind": 0, "simulator": 0, "estimator": 0}
    assert "[wind] " in err and "[simulator] " in err  # output prefixed by node name


@pytest.mark.parametrize(
    "args",
    [("--preset", "yang2004"), ("--set", "wind_compensation=false", "--duration", "3")],
    ids=["sprung-mass", "no-wind-compensation"],
)
def test_a_lateral_estimator_that_does_not_compensate_still_runs_the_graph(
    ros_env: dict[str, str], args: tuple[str, ...]
) -> None:
    """The simulator waits for every lateral estimator's anemometer subscription: one that
    does not compensate the wind (the paper's sprung mass, which has no sway to remove, or
    ``wind_compensation=false``) subscribes too and ignores the readings, so the graph runs
    to its end instead of timing out after 30 s."""
    status, out, err = run_to_end(
        ["-m", "vbi_ros.cli.main", "launch", *args, "--real-time-factor", "0"],
        ros_env,
        timeout_s=180,
    )
    assert status == 0, (out + err)[-3000:]
    assert "graph ended: simulator finished" in out + err
    assert "subscribers matched" not in err and "Traceback" not in err
