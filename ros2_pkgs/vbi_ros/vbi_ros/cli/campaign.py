"""``vbi campaign FILE``: a Monte Carlo campaign of offline runs, scored, on Dask distributed.

The campaign file (TOML, ``docs/campaigns.md``) names a base scenario and a grid; every grid
point is one run, simulated offline and scored against the run's own model modes
(:mod:`sim_core.campaign`). The runs execute on a ``LocalCluster`` of ``--workers``
single-threaded processes on 127.0.0.1 (no dashboard), or on the cluster of
``--scheduler ADDRESS``. Rows stream into ``DIR/runs.csv`` and ``DIR/runs.jsonl`` as runs
finish, with a progress bar on stderr; ``--resume`` skips the runs ``DIR`` holds as
finished (the directory must hold this campaign, as its fingerprint says: the same
settings and code); a failing run is recorded with its error line. Only one campaign at a
time writes into a ``DIR`` (a lock). A campaign cut short by its surroundings (the scheduler
gone, a full disk) says so in one line on stderr and exits with status 1; its rows so far
stay, and ``--resume`` runs the rest. ``--bags`` writes each run's
vehicle streams to ``DIR/bags/RUN_ID`` and its scenario to ``DIR/bags/RUN_ID.toml``
(:func:`write_run_bag`): what ``vbi play`` replays to an estimator node, and ``vbi score``
scores its recorded estimates (``docs/your_estimator.md``). At the end it prints the
summary (per grid cell: median and 10-90 % range of each error, detection rate; for a
``[change]`` campaign the detection of each damage case) and draws the error distributions
to ``DIR/errors_CHANNEL.png``, and writes the methods' leaderboard, ``DIR/report.html``
(:mod:`vbi_ros.report`; rewritten from every row at the end of each session, ``--resume``
included).

JSON (``--json``): ``{"campaign", "source", "out", "runs", "finished", "failed",
"skipped", "wall_s", "workers", "summary": [...], "change": [...], "figures": [...],
"method_errors": [{"key", "channel", "method", "error"}], "report"}``: ``method_errors``
lists each method (other than ``estimator``) that failed on a run, which the run's row holds
too (``method_errors``; the run's other methods kept their results); ``report`` is the path
of report.html.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from vbi_ros.cli.common import CliError, CommandResult, Progress

HELP = "run a Monte Carlo campaign of offline runs on Dask (LocalCluster or a scheduler)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``FILE``, ``--scheduler``, ``--workers``, ``--out``, ``--resume``, ``--bags``."""
    parser.add_argument("file", metavar="FILE", help="campaign file (.toml)")
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running Dask scheduler (tcp://HOST:PORT); default: a LocalCluster",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=2,
        metavar="N",
        help="LocalCluster worker processes, one thread each (default 2)",
    )
    parser.add_argument(
        "--out", metavar="DIR", help="output directory (default: campaign_out/NAME)"
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue DIR's campaign: skip finished runs"
    )
    parser.add_argument(
        "--bags", action="store_true", help="write each run's vehicle streams as a bag"
    )


class ProgressBar:
    """``[#####.....] 3/4 runs, 1 failed, 0:32`` on stderr: redrawn in place on a terminal,
    one line per finished run otherwise."""

    def __init__(self, *, quiet: bool, stream: TextIO | None = None) -> None:
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.start = time.monotonic()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, done: int, total: int, failed: int) -> None:
        if self.quiet:
            return
        width = 30
        filled = round(width * done / total) if total else width
        elapsed = int(time.monotonic() - self.start)
        text = (
            f"  [{'#' * filled}{'.' * (width - filled)}] {done}/{total} runs"
            f"{f', {failed} failed' if failed else ''}, {elapsed // 60}:{elapsed % 60:02d}"
        )
        if self.tty:
            self.stream.write("\r" + text + ("\n" if done >= total else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def write_run_bag(result: Any, scenario: Any, path: str) -> None:
    """The run's vehicle streams as a rosbag2 MCAP bag at ``path`` (the project's writer),
    and the run's scenario beside it (``PATH.toml``, :func:`sim_core.scenario.to_toml`: what
    ``vbi launch --scenario`` gives an estimator node that replays the bag).

    Topics as the simulator node publishes them (:mod:`vbi_ros.nodes.simulator_node`, its
    default rates), written in its order at each instant: ``/clock``;
    ``/vehicle/imu/data_raw`` at every sample received, stamped by the IMU driver
    (``result.imu_stamp_ns``); ``/vehicle/odom`` at every ``ODOMETRY_EVERY``-th, its forward
    speed the wheel-speed odometry's (:class:`sim_core.sensors.odometry.WheelSpeedModel`,
    stream ``"odometry"``) from the car's speed; ``/vehicle/anemometer`` at the anemometer's
    instants (stamped at the instant, FLU ``anemometer_link``), when the scenario has one;
    ``/vehicle/gnss/fix`` at ``GNSS_RATE_HZ`` (field sensors: the receiver's correlated
    error, latency and outages of :class:`sim_core.sensors.gnss.GnssModel`; ideal: white
    noise of the node's default ``gnss_sigma_m``; stream ``"gnss"``); latched
    ``/bridge/modes`` (the run's model, damping ratios zero) and ``/tf_static``
    (:func:`vbi_ros.bag.frames.sensor_transforms`). The offline record holds the IMU and
    anemometer outputs exactly; for the pose it holds the station, the pass (lane and
    heading) and the bounce, so the odometry's sway, roll, pitch and their rates are zero,
    and its forward speed is measured from the car's speed (not the body's forward
    velocity; a bag recorded by ``vbi launch --record`` has both). Each message is encoded
    by rclpy and encoded again by rosbags (:func:`vbi_ros.bag.definitions.jazzy_typestore`),
    which zeroes the alignment padding rclpy leaves uninitialised (as ``vbi bag canonical``
    does), so that the same run gives the same bytes.
    """
    import numpy as np
    from rclpy.serialization import serialize_message as rclpy_cdr

    from sim_core.scenario import to_toml
    from sim_core.sensors.gnss import GnssModel
    from sim_core.sensors.imu import ImuModel
    from sim_core.sensors.odometry import WheelSpeedModel
    from sim_core.vehicle.passes import scenario_passes
    from vbi_ros import conversions, names
    from vbi_ros.bag.definitions import jazzy_typestore
    from vbi_ros.bag.frames import TF_STATIC_TYPE, sensor_transforms, tf_static_cdr
    from vbi_ros.bag.qos import QosProfile
    from vbi_ros.bag.writer import BagWriter
    from vbi_ros.nodes.simulator_node import GNSS_RATE_HZ, GNSS_SIGMA_M, ODOMETRY_EVERY

    store = jazzy_typestore()

    def serialize_message(msg: Any) -> bytes:
        msgtype = type(msg).__module__.split(".")[0] + "/msg/" + type(msg).__name__
        return bytes(store.serialize_cdr(store.deserialize_cdr(rclpy_cdr(msg), msgtype), msgtype))

    sensor = QosProfile(history="keep_last", depth=10000, reliability="reliable")
    latched = QosProfile(depth=1, durability="transient_local")
    anemometer = scenario.anemometer.enabled and result.anemometer_t_s.size > 0
    writer = BagWriter(Path(path), custom_data={"scenario": scenario.name})
    writer.add_topic(names.CLOCK, "rosgraph_msgs/msg/Clock", offered_qos=[sensor])
    writer.add_topic(names.IMU, "sensor_msgs/msg/Imu", offered_qos=[sensor])
    writer.add_topic(names.ODOMETRY, "nav_msgs/msg/Odometry", offered_qos=[sensor])
    if anemometer:
        writer.add_topic(
            names.VEHICLE_ANEMOMETER, "geometry_msgs/msg/Vector3Stamped", offered_qos=[sensor]
        )
    writer.add_topic(names.GNSS_FIX, "sensor_msgs/msg/NavSatFix", offered_qos=[sensor])
    writer.add_topic(
        names.BRIDGE_MODES, "vbi_interfaces/msg/ModalFrequencies", offered_qos=[latched]
    )
    writer.add_topic(names.TF_STATIC, TF_STATIC_TYPE, offered_qos=[latched])
    imu = ImuModel(scenario.imu, scenario.rng("imu"), realism=scenario.sensors.realism)
    accel_var, gyro_var = imu.variances
    writer.write(names.TF_STATIC, 0, tf_static_cdr(sensor_transforms(scenario), 0))
    modes = conversions.modal_frequencies_message(
        0,
        scenario.name,
        result.modal_frequencies_hz,
        result.modal_kinds,
        np.zeros_like(result.modal_frequencies_hz),
    )
    writer.write(names.BRIDGE_MODES, 0, serialize_message(modes))
    passes = scenario_passes(scenario, result.deck_length_m)
    # the generators in the simulator node's order: GNSS, then the odometry's
    gnss_rng = scenario.rng("gnss")
    sensors = scenario.sensors
    bridge = scenario.bridge
    pylons = (bridge.cable_stayed.side_span_m,) if bridge.kind == "cable_stayed" else ()
    gnss = GnssModel(sensors, gnss_rng, GNSS_RATE_HZ, pylons) if sensors.field else None
    wheel_speed = WheelSpeedModel(sensors, scenario.rng("odometry"))
    gnss_every = max(1, round(scenario.imu.rate_hz / GNSS_RATE_HZ))
    wind_ns = [conversions.seconds_to_ns(float(t)) for t in result.anemometer_t_s]
    j = 0
    for i, t_s in enumerate(result.t_s):
        t_ns = conversions.seconds_to_ns(float(t_s))
        writer.write(names.CLOCK, t_ns, serialize_message(conversions.clock_message(t_ns)))
        if result.imu_received[i]:
            writer.write(
                names.IMU,
                t_ns,
                serialize_message(
                    conversions.imu_message(
                        int(result.imu_stamp_ns[i]),
                        result.imu_specific_force_mps2[i],
                        result.imu_angular_velocity_rps[i],
                        accel_variance_m2ps4=accel_var,
                        gyro_variance_r2ps2=gyro_var,
                    )
                ),
            )
        current = passes[int(result.pass_index[i])]
        position = conversions.mass_centre_in_map(
            (result.x_m[i], current.lane_offset_m, result.u_vehicle_m[i]),
            scenario.test_car.cg_height_m,
        )
        if i % ODOMETRY_EVERY == 0:
            speed = wheel_speed.speed_mps(float(result.car_speed_mps[i]))
            odom = conversions.odometry_message(
                t_ns,
                position,
                (speed, 0.0, 0.0),
                roll_rad=0.0,
                pitch_rad=0.0,
                roll_rate_rps=0.0,
                pitch_rate_rps=0.0,
                yaw_rad=0.0 if current.heading > 0 else math.pi,
            )
            writer.write(names.ODOMETRY, t_ns, serialize_message(odom))
        while anemometer and j < len(wind_ns) and wind_ns[j] <= t_ns:
            reading = conversions.vector3_stamped_message(wind_ns[j], result.anemometer_mps[j])
            writer.write(names.VEHICLE_ANEMOMETER, t_ns, serialize_message(reading))
            j += 1
        if i % gnss_every == 0:
            fix = _fix(t_ns, position, gnss, gnss_rng, GNSS_SIGMA_M)
            if fix is not None:
                writer.write(names.GNSS_FIX, t_ns, serialize_message(fix))
    writer.close()
    Path(path + ".toml").write_text(to_toml(scenario), encoding="utf-8")


def _fix(t_ns: int, position: Any, gnss: Any, rng: Any, sigma_m: float) -> Any:
    """One GNSS epoch's NavSatFix as the simulator node publishes it: the field receiver's
    fix (None in a pylon's shade), or the ideal one's white noise of ``sigma_m`` (vertical
    twice it)."""
    import numpy as np

    from sim_core.geodesy import KPH_DATUM, map_to_geodetic
    from vbi_ros import conversions

    if gnss is None:
        noise = rng.normal(0.0, 1.0, 3) * np.array([sigma_m, sigma_m, 2.0 * sigma_m])
        return conversions.navsatfix_message(
            t_ns,
            map_to_geodetic(position + noise, KPH_DATUM),
            horizontal_sigma_m=sigma_m,
            vertical_sigma_m=2.0 * sigma_m,
        )
    measured = gnss.fix(t_ns, position)
    if measured is None:
        return None
    stamp_ns, antenna = measured
    horizontal, _, vertical = gnss.sigma_m
    return conversions.navsatfix_message(
        stamp_ns,
        map_to_geodetic(antenna, KPH_DATUM),
        horizontal_sigma_m=float(horizontal),
        vertical_sigma_m=float(vertical),
    )


def figures(campaign: Any, rows: dict[str, Any], out: Path) -> list[str]:
    """Per channel, the error distributions of every cell, method and pass count as strips
    (log scale, median as bar), one panel per mode: ``out/errors_CHANNEL.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from sim_core.campaign.scoring import SPECS, WHEN
    from sim_core.campaign.summary import cells, errors_of

    groups = cells(campaign, rows)
    written = []
    rng = np.random.default_rng(0)
    for channel in campaign.channels:
        spec = SPECS[channel]
        combos = [
            (cell, method, when)
            for cell in groups
            for method in campaign.methods_of(channel)
            for when in WHEN
        ]
        fig, axes = plt.subplots(1, 2, figsize=(max(6.0, 0.6 * len(combos) + 3), 4.5), sharey=True)
        for mode, ax in enumerate(axes):
            labels = []
            for k, (cell, method, when) in enumerate(combos):
                e = 100 * errors_of(groups[cell], channel, method, when, mode)
                e = np.where(np.isfinite(e), e, 100.0)
                x = k + 0.15 * rng.uniform(-1, 1, e.size)
                ax.plot(
                    x,
                    np.maximum(e, 1e-3),
                    "o",
                    ms=4,
                    alpha=0.7,
                    color="C0" if when == "first" else "C1",
                )
                ax.plot([k - 0.3, k + 0.3], [np.median(e)] * 2, "k-", lw=2)
                passes = "1 pass" if when == "first" else "all passes"
                labels.append(
                    f"{cell}\n{method}, {passes}" if len(groups) > 1 else f"{method}\n{passes}"
                )
            ax.axhline(100 * campaign.hit_fraction, color="C3", ls="--", lw=1)
            ax.set_yscale("log")
            ax.set_xticks(range(len(labels)), labels, fontsize=6, rotation=60, ha="right")
            ax.set_title(f"{spec.label}{mode + 1}", fontsize=9)
            ax.grid(True, which="both", axis="y", alpha=0.3)
        axes[0].set_ylabel("|f - f_mode| / f_mode (%); none found = 100 %")
        fig.suptitle(
            f"campaign {campaign.name}, {channel} channel: error distributions "
            f"(dashed: {100 * campaign.hit_fraction:g} %)",
            fontsize=9,
        )
        fig.tight_layout()
        path = out / f"errors_{channel}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(str(path))
    return written


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def run(args: argparse.Namespace, scenario: Any, progress: Progress) -> CommandResult:
    """Load the campaign, run it, print the summary and draw the figures."""
    from sim_core.campaign import load
    from sim_core.campaign.errors import CampaignInterruptedError
    from sim_core.campaign.execute import run_campaign
    from sim_core.campaign.probe import check_address, probe_tcp
    from sim_core.campaign.summary import (
        change_summary,
        format_change,
        format_summary,
        summary,
    )
    from vbi_ros.report import write_report

    for option in ("preset", "scenario", "seed"):
        if getattr(args, option, None) is not None:
            raise CliError(f"--{option}: the campaign file names its scenario ([base], [grid])")
    address = check_address(args.scheduler) if args.scheduler is not None else None
    if address is None and args.workers < 1:
        raise CliError(f"--workers {args.workers}: need at least 1")
    campaign = load(args.file)
    if address is not None and address[0] == "tcp":
        probe_tcp(address[1], address[2])  # before the output directory is touched
    out = Path(args.out) if args.out else Path("campaign_out") / campaign.name
    try:
        done = run_campaign(
            campaign,
            out,
            scheduler=args.scheduler,
            workers=args.workers,
            resume=args.resume,
            bag_writer=write_run_bag if args.bags else None,
            progress=ProgressBar(quiet=progress.quiet),
        )
    except CampaignInterruptedError as exc:
        sys.stderr.write(f"vbi campaign: {exc}\n")
        return CommandResult(data={}, text="", exit_code=1)
    entries = summary(campaign, done.rows)
    changes = change_summary(campaign, done.rows, done.spectra)
    drawn = figures(campaign, done.rows, out) if done.rows else []
    report = write_report(campaign, done.rows, out, wall_s=done.wall_s)
    failures = [r for r in done.rows.values() if r.get("status") != "ok"]
    method_errors = [
        {"key": r["key"], "channel": channel, "method": method, "error": line}
        for r in done.rows.values()
        for channel, failed in r.get("method_errors", {}).items()
        for method, line in failed.items()
    ]
    where = f"scheduler {args.scheduler}" if args.scheduler else f"{args.workers} local workers"
    lines = [
        f"campaign {campaign.name} ({campaign.source}): {len(done.rows)} of "
        f"{len(campaign.runs)} runs finished, {len(failures)} failed, {done.skipped} resumed; "
        f"{done.wall_s:.1f} s wall on {where}; rows in {out / 'runs.csv'}",
        *format_summary(campaign, entries),
        *format_change(campaign, changes),
        *(f"  failed: {r['key']}: {r['error']}" for r in failures),
        *(
            f"  method failed: {e['key']}: {e['channel']} {e['method']}: {e['error']}"
            for e in method_errors
        ),
        *(f"  figure: {path}" for path in drawn),
        f"  report: {report}",
    ]
    data = {
        "campaign": campaign.name,
        "source": campaign.source,
        "out": str(out),
        "runs": len(campaign.runs),
        "finished": len(done.rows),
        "failed": len(failures),
        "skipped": done.skipped,
        "wall_s": done.wall_s,
        "workers": done.workers,
        "summary": [{k: _finite(v) for k, v in e.items()} for e in entries],
        "change": [{k: _finite(v) for k, v in e.items() if k != "rows"} for e in changes],
        "figures": drawn,
        "method_errors": method_errors,
        "report": str(report),
    }
    return CommandResult(data=data, text="\n".join(lines))
