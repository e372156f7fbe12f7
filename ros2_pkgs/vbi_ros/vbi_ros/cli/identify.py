"""``vbi identify BAG``: the online estimator over a bag's IMU and odometry, offline.

The same code as the estimator node (:mod:`sim_core.identify.tracker`), with the same
default settings (the scenario's deck from 0 to its length); ``--set KEY=VALUE`` overrides
any field of ``EstimatorConfig`` (as the node's parameters do). JSON (``--json``):
``{"bag", "channel", "config", "imu_samples", "odometry_samples", "anemometer_samples",
"estimates", "crossings", "result": {..., "peaks": [...]}, "finals": [...], "truth":
{"model", "modes"} | null, "wind_compensated", "identification": {"identified",
"unmatched", "tentative"}, "warnings"}``. ``identification`` splits the result's peaks
against the recorded ``/bridge/modes`` (:func:`vbi_ros.results.classify_against_modes`):
confirmed peaks with a mode of the channel's kind within 5 % are ``identified`` (the mode,
its label, the error), confirmed ones without such a mode are ``unmatched``, and the rest
are ``tentative``, with no mode and no error; without ``/bridge/modes`` in the bag every
confirmed peak is ``unmatched``. The lateral channel uses the bag's ``/vehicle/anemometer``
when it has it (the wind compensation).

``--estimator NAME`` runs another estimator of the plug-in interface (``vbi estimators``
lists them; :mod:`sim_core.identify.plugin`): a built-in variant with the same ``--set``
fields, or a plug-in, whose ``--set KEY=VALUE`` are its own settings (YAML values; ``--set
channel=...`` or ``--channel`` chooses the channel). The JSON then says ``"estimator":
NAME`` and ``config`` holds the plug-in's settings.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import TYPE_CHECKING, Any

from vbi_ros import names
from vbi_ros.cli.common import CliError, CommandResult, Progress
from vbi_ros.cli.info import warn

if TYPE_CHECKING:
    from sim_core.identify.tracker import EstimatorConfig
    from vbi_ros.bag.identify import IdentifyResult
    from vbi_ros.bag.reader import BagReader

#: The IMU channels (``sim_core.identify.tracker.CHANNEL_AXIS``; kept here so that the
#: parser is built without the estimator's imports; a test keeps the two equal).
CHANNELS: tuple[str, ...] = ("lateral", "vertical")

#: The message types that the estimator reads.
IMU_TYPE = "sensor_msgs/msg/Imu"
ODOMETRY_TYPE = "nav_msgs/msg/Odometry"

HELP = (
    "identify the lateral (or vertical) frequencies offline from a bag (the estimator node's code)"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``BAG``, the topics, and ``--set`` overrides of the estimator settings."""
    parser.add_argument("bag", metavar="BAG", help="bag directory, .mcap or .db3 file")
    add_estimator_arguments(parser)
    add_plugin_argument(parser)


def add_plugin_argument(parser: argparse.ArgumentParser) -> None:
    """``--estimator NAME``: which estimator of the plug-in interface runs."""
    parser.add_argument(
        "--estimator",
        default="estimator",
        metavar="NAME",
        help="estimator to run: a built-in or an installed plug-in (vbi estimators), or "
        "module:attribute (default estimator)",
    )


def parse_settings(overrides: list[str], known: list[str] | None = None) -> dict[str, Any]:
    """``KEY=VALUE`` items as settings (YAML values): a plug-in's, or with ``known`` only
    those keys (a built-in's ``EstimatorConfig`` fields)."""
    import yaml

    parsed: dict[str, Any] = {}
    for item in overrides:
        key, sep, text = item.partition("=")
        if known is not None and (not sep or key not in known):
            raise CliError(f"--set {item}: expected KEY=VALUE with KEY one of {', '.join(known)}")
        if not sep or not key:
            raise CliError(f"--set {item}: expected KEY=VALUE")
        try:
            parsed[key] = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or type(exc).__name__
            raise CliError(f"--set {item}: {text!r} is not a value ({problem})") from None
    return parsed


def method_and_settings(
    name: str, scenario: Any, overrides: list[str], channel: str
) -> tuple[EstimatorConfig, dict[str, Any] | None]:
    """The config (channel and deck; a built-in's settings) and a plug-in's settings (None
    for a built-in) of ``--estimator NAME`` and its ``--set`` items.

    Raises:
        CliError: an unknown estimator (one line listing the known ones), a bad setting.
    """
    from sim_core.identify.plugin import BUILTINS, builtin_config
    from sim_core.identify.tracker import EstimatorConfig
    from vbi_ros.cli.estimators import factory

    if name in BUILTINS:  # the variant's own fields (paper: method window) in its config
        return builtin_config(name, estimator_config(scenario, overrides, channel)), None
    factory(name)
    settings = parse_settings(overrides)
    chosen = str(settings.pop("channel", channel))
    config = EstimatorConfig.for_channel(chosen, bridge_end_m=float(scenario.deck_length_m))
    return config, settings


def add_estimator_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of every command that runs the estimator over bags (``identify``,
    ``compare``): the topics, the channel and ``--set`` overrides."""
    parser.add_argument("--imu-topic", default=names.IMU, help=f"default {names.IMU}")
    parser.add_argument("--odom-topic", default=names.ODOMETRY, help=f"default {names.ODOMETRY}")
    parser.add_argument(
        "--channel",
        choices=CHANNELS,
        default="lateral",
        help="IMU channel; the vertical one has its own defaults (EstimatorConfig.vertical)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="estimator setting, e.g. --set window_s=20 (fields of EstimatorConfig)",
    )


def estimator_config(
    scenario: Any, overrides: list[str], channel: str = "lateral"
) -> EstimatorConfig:
    """The node's default settings for ``scenario`` and ``channel`` (as the node's
    ``channel`` parameter chooses them; ``--set channel=...`` chooses too) with
    ``KEY=VALUE`` overrides."""
    from sim_core.config import from_mapping
    from sim_core.identify.tracker import EstimatorConfig, breaks_inside

    known = [f.name for f in dataclasses.fields(EstimatorConfig)]
    parsed = parse_settings(overrides, known)
    # An unknown channel is the config's own ConfigError: one line, exit status 2.
    channel = str(parsed.get("channel", channel))
    base = EstimatorConfig.for_map(channel, scenario)
    values: dict[str, Any] = {name: getattr(base, name) for name in known}
    values.update(parsed)
    if "span_breaks_m" not in parsed:  # a narrowed deck keeps the map's breaks inside it
        values["span_breaks_m"] = breaks_inside(
            base.span_breaks_m, values["bridge_start_m"], values["bridge_end_m"]
        )
    return from_mapping(EstimatorConfig, values, where="--set")


def identify_bag(
    reader: BagReader,
    config: EstimatorConfig,
    args: argparse.Namespace,
    scenario: Any,
    settings: dict[str, Any] | None = None,
) -> IdentifyResult:
    """:func:`~vbi_ros.bag.identify.identify` on the topics that the command line names.

    Raises:
        CliError: a named topic of the bag holds another message type than the estimator
            reads.
    """
    from vbi_ros.bag.identify import identify

    for topic, expected in ((args.imu_topic, IMU_TYPE), (args.odom_topic, ODOMETRY_TYPE)):
        found = reader.topics.get(topic)
        if found is not None and found.msgtype != expected:
            held = found.msgtype or "messages without a schema"
            raise CliError(f"{reader.path}: topic {topic} holds {held}, not {expected}")
    return identify(
        reader,
        config,
        imu_topic=args.imu_topic,
        odometry_topic=args.odom_topic,
        scenario=scenario,
        method=getattr(args, "estimator", "estimator"),
        settings=settings,
    )


def run(args: argparse.Namespace, scenario: Any, progress: Progress) -> CommandResult:
    """Feed the bag's IMU and odometry to the estimator; report what it found."""
    from vbi_ros.bag.reader import BagReader
    from vbi_ros.results import classification_lines, classify_against_modes, estimate_dict

    config, settings = method_and_settings(args.estimator, scenario, args.set, args.channel)
    reader = BagReader(args.bag)
    warnings = list(reader.warnings)
    found = identify_bag(reader, config, args, scenario, settings)
    best = found.result
    if best is None:
        warnings.append(
            f"no estimate: the car's record on the bridge [{config.bridge_start_m:g}, "
            f"{config.bridge_end_m:g}] m is shorter than min_window_s = {config.min_window_s:g} s"
        )
    warn("identify", warnings)
    truth = {"model": found.model, "modes": found.modes} if found.modes else None
    result = estimate_dict(best) if best else None
    identification = classify_against_modes(
        result["peaks"] if result else [], found.modes, config.channel
    )
    data = {
        "bag": str(reader.path),
        "estimator": args.estimator,
        "channel": config.channel,
        "config": dataclasses.asdict(config) if settings is None else settings,
        "imu_samples": found.imu_samples,
        "odometry_samples": found.odometry_samples,
        "anemometer_samples": found.anemometer_samples,
        "estimates": len(found.estimates),
        "crossings": found.passes,
        "result": result,
        "finals": [estimate_dict(e) for e in found.estimates if e.final],
        "truth": truth,
        "wind_compensated": bool(best.wind_compensated) if best else False,
        "identification": identification,
        "warnings": warnings,
    }
    lines = [
        f"{reader.path}: {found.imu_samples} IMU and {found.odometry_samples} odometry samples, "
        f"{len(found.estimates)} estimates, {found.passes} crossings"
    ]
    if best is not None:
        kind = "final" if best.final else "last (crossing not finished)"
        if settings is not None:
            span = f"{args.estimator}, {best.passes_combined} pass(es)"
        elif config.method == "welch":
            removed = ""
            if config.removes_vehicle:
                cancelled = config.channel == "vertical" and config.cancel_roughness
                removed = ", car removed" + (", road cancelled" if cancelled else "")
                if best.wind_compensated:
                    removed += ", wind compensated"
            span = (
                f"{best.windows_combined} window{'s' if best.windows_combined != 1 else ''} "
                f"of {best.window_length_s:g} s from {best.passes_combined} "
                f"pass{'es' if best.passes_combined != 1 else ''}{removed}"
            )
        else:
            span = f"one window of {best.window_length_s:.2f} s"
        lines.append(
            f"{kind} estimate ({span}) ending at {best.window_end_ns / 1e9:.3f} s, "
            f"{config.channel} peaks (*: confirmed):"
        )
        for peak in best.peaks:
            mark = "*" if peak.confirmed else " "
            snr = f"  snr {peak.snr_db:5.1f} dB" if peak.snr_db is not None else ""
            lines.append(f" {mark}{peak.frequency_hz:8.4f} Hz{snr}")
        if found.modes:
            lines.append("against the modes of /bridge/modes:")
            lines += classification_lines(identification)
    return CommandResult(data=data, text="\n".join(lines))
