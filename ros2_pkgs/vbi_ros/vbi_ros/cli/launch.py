"""``vbi launch``: start the ROS 2 node graph, one process per node, and report the result.

The default graph (DESIGN.md, node table): ``recorder`` (with ``--record``, started first
and stopped last, so it holds everything), ``wind``, ``simulator`` (the run ends when it
ends) and ``estimator``; ``--vertical`` adds ``estimator_vertical``, the same node on the
IMU's vertical channel (``channel:=vertical``). Every node gets the scenario (``--preset``
or ``--scenario``) and ``--seed``; ``--params FILE`` (a ROS parameter file, ``node:
ros__parameters:``) comes after them, so it can override any parameter. ``--launch FILE``
replaces the default graph by a ``launch_ros``-style YAML description (see
:mod:`vbi_ros.launcher`). ``--foxglove`` adds the ``foxglove`` node, which serves every topic to
Foxglove on ws://127.0.0.1:8765 (``--foxglove-port``; :mod:`vbi_ros.nodes.foxglove_node`).
At the end the estimators' final estimates are printed against the bridge model's modes:
confirmed peaks with a mode of the channel's kind within 5 % as identified modes (with the
error), confirmed peaks without one apart, tentative peaks apart with no mode and no error
(:func:`vbi_ros.results.classify_against_modes`).

A graph without a simulator has no ``/clock``: its nodes wait for one, so ``--duration`` is
then wall time (without it, the graph runs until Ctrl-C), and a line on stderr says so. A
node that had to be killed at the stop fails the command; if the bag was not closed, it is
salvaged into ``<DIR>_reindexed`` (:func:`vbi_ros.bag.recover.reindex`) and reported as
incomplete. SIGHUP stops the graph as SIGINT and SIGTERM do.

``--estimator NAME`` makes every estimator node host that estimator of the plug-in
interface (its ``estimator`` parameter; ``vbi estimators`` lists them), and ``--set
KEY=VALUE`` gives the estimator nodes a setting (a built-in's: a field of
``EstimatorConfig``; a plug-in's: its own), after ``--params`` and the launch file's. The
node publishes the estimates on its topic (``/estimator/lateral_frequencies``, or the
vertical one), which the recorder records.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from vbi_ros.cli.common import CliError, CommandResult, Progress
from vbi_ros.results import classification_lines, classify_against_modes

HELP = "start the ROS 2 node graph (wind, simulator, estimator, recorder) as processes"

NODE_EXECUTABLES = {
    "wind": "wind_node",
    "simulator": "simulator_node",
    "estimator": "estimator_node",
    "estimator_vertical": "estimator_node",
    "recorder": "recorder_node",
    "foxglove": "foxglove_node",
}
DEFAULT_NODES = ("wind", "simulator", "estimator")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Graph, pacing, recording and parameter options."""
    parser.add_argument(
        "--nodes",
        metavar="LIST",
        help="comma-separated nodes to start, of "
        f"{','.join(NODE_EXECUTABLES)} (default: wind,simulator,estimator, plus "
        "recorder with --record and estimator_vertical with --vertical)",
    )
    parser.add_argument(
        "--vertical",
        action="store_true",
        help="also identify the vertical frequencies (node estimator_vertical)",
    )
    parser.add_argument(
        "--real-time-factor",
        type=float,
        default=1.0,
        metavar="X",
        help="simulated seconds per wall second; 0 = as fast as possible (default 1)",
    )
    parser.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="simulated time, s (default: until the test car has left the deck)",
    )
    parser.add_argument("--record", metavar="DIR", help="record every topic to this bag")
    add_record_arguments(parser)
    parser.add_argument("--params", metavar="FILE", help="ROS parameter file for the nodes")
    parser.add_argument(
        "--estimator",
        metavar="NAME",
        help="the estimator the estimator nodes host: a built-in or an installed plug-in "
        "(vbi estimators), or module:attribute (default estimator)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a setting of the estimator nodes' estimator (a built-in's: EstimatorConfig fields)",
    )
    parser.add_argument(
        "--launch", metavar="FILE", help="launch description (launch_ros YAML) to run instead"
    )
    parser.add_argument(
        "--foxglove",
        action="store_true",
        help="serve every topic to Foxglove over its WebSocket protocol (node foxglove)",
    )
    parser.add_argument(
        "--foxglove-port",
        type=int,
        metavar="PORT",
        help="the Foxglove server's port on 127.0.0.1 (default 8765; 0: a free one, logged; "
        "implies --foxglove)",
    )
    parser.add_argument(
        "launch_file",
        nargs="?",
        metavar="FILE",
        help="as --launch FILE; or PACKAGE FILE, a launch file of an installed package "
        "(vbi_ros kph_graph.launch.yaml), as ros2 launch takes them",
    )
    parser.add_argument(
        "launch_arguments",
        nargs="*",
        metavar="NAME:=VALUE",
        help="launch arguments of the launch file (its `arg` entries)",
    )
    _take_late_launch_arguments(parser)
    parser.add_argument(
        "--show-args",
        action="store_true",
        help="list the launch file's arguments (name, default, description) and exit",
    )
    parser.add_argument(
        "--grace",
        type=float,
        default=5.0,
        metavar="S",
        help="wait after SIGINT and after SIGTERM before the next signal (default 5 s)",
    )


def _take_late_launch_arguments(parser: argparse.ArgumentParser) -> None:
    """Let ``NAME:=VALUE`` launch arguments come after options too (``vbi launch FILE
    --duration 3 window_s:=20.0``), as ``ros2 launch`` takes them: argparse fills the
    positionals from their first run only, so the later ones are taken from what it left."""
    parse_known_args = parser.parse_known_args

    def parse(
        args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        found, extras = parse_known_args(args, namespace)
        late = [a for a in extras if ":=" in a and not a.startswith("-")]
        if late:
            found.launch_arguments = [*(getattr(found, "launch_arguments", None) or []), *late]
            extras = [a for a in extras if not (":=" in a and not a.startswith("-"))]
        return found, extras

    parser.parse_known_args = parse  # type: ignore[method-assign,assignment]


def add_record_arguments(parser: argparse.ArgumentParser) -> None:
    """The recording options of ``ros2 bag record`` (Jazzy) that the recorder takes; each
    sets the recorder parameter of the same meaning (docs/bags.md has the mapping)."""
    group = parser.add_argument_group("recording (with --record; as ros2 bag record)")
    group.add_argument(
        "--topics", nargs="+", default=[], metavar="TOPIC", help="record only these topics"
    )
    group.add_argument("--regex", "-e", metavar="RE", help="record topics matching RE too")
    group.add_argument(
        "--exclude-topics", nargs="+", default=[], metavar="TOPIC", help="never these topics"
    )
    group.add_argument(
        "--exclude-regex",
        metavar="RE",
        help="never topics matching RE (default: /rosout and /parameter_events)",
    )
    group.add_argument(
        "--max-bag-size",
        type=int,
        metavar="BYTES",
        help="split into a new .mcap file at this size (0: never; minimum 1024)",
    )
    group.add_argument(
        "--max-bag-duration",
        type=float,
        metavar="S",
        help="split into a new .mcap file every S s of sim time (0: never)",
    )
    group.add_argument(
        "--compression",
        choices=("none", "lz4", "zstd"),
        help="MCAP chunk compression (default none, as ros2 bag record's MCAP storage)",
    )


def record_parameters(args: argparse.Namespace) -> dict[str, Any]:
    """The recorder's parameters of the recording options (none given: {}).

    Raises:
        CliError: an option without ``--record``, or a size or duration out of range.
    """
    values: dict[str, Any] = {}
    for option, name in (("topics", "topics"), ("exclude_topics", "exclude_topics")):
        if getattr(args, option, None):
            values[name] = [str(t) for t in getattr(args, option)]
    for option, name in (("regex", "regex"), ("exclude_regex", "exclude_regex")):
        if getattr(args, option, None) is not None:
            values[name] = str(getattr(args, option))
    size = getattr(args, "max_bag_size", None)
    if size is not None:
        if size != 0 and not 1024 <= size < 1 << 62:
            raise CliError(f"--max-bag-size {size}: 0 (no split) or at least 1024 bytes")
        values["max_bag_size_bytes"] = int(size)
    duration = getattr(args, "max_bag_duration", None)
    if duration is not None:
        if not (math.isfinite(duration) and 0.0 <= duration < 1e9):
            raise CliError(f"--max-bag-duration {duration!r}: 0 (no split) or seconds > 0")
        values["max_bag_duration_s"] = float(duration)
    if getattr(args, "compression", None) is not None:
        values["compression"] = str(args.compression)
    if values and not args.record:
        raise CliError("the recording options (--topics, --max-bag-size, ...) need --record DIR")
    return values


def _node_list(args: argparse.Namespace) -> list[str]:
    if args.nodes is None:
        nodes = list(DEFAULT_NODES) + (["recorder"] if args.record else [])
    else:
        nodes = [n.strip() for n in args.nodes.split(",") if n.strip()]
        unknown = [n for n in nodes if n not in NODE_EXECUTABLES]
        if unknown or not nodes:
            raise CliError(
                f"--nodes {args.nodes!r}: unknown node(s) {unknown} "
                f"(known: {', '.join(NODE_EXECUTABLES)})"
            )
        if len(set(nodes)) != len(nodes):
            raise CliError(f"--nodes {args.nodes!r} names a node twice")
    if args.record and "recorder" not in nodes:
        nodes.append("recorder")
    if _foxglove(args) and "foxglove" not in nodes:
        nodes.append("foxglove")
    if getattr(args, "vertical", False) and "estimator_vertical" not in nodes:
        nodes.append("estimator_vertical")
    if "recorder" in nodes and not args.record:
        raise CliError("the recorder needs --record DIR")
    # The recorder starts first and stops last; the foxglove node next, so that its start-up
    # is over before the simulator steps.
    return sorted(nodes, key=lambda n: (n != "recorder", n != "foxglove"))


def _foxglove(args: argparse.Namespace) -> bool:
    """Whether the graph gets the Foxglove node (``--foxglove`` or ``--foxglove-port``)."""
    return (
        bool(getattr(args, "foxglove", False)) or getattr(args, "foxglove_port", None) is not None
    )


def _scenario_source(args: argparse.Namespace) -> str:
    if getattr(args, "scenario", None):
        return str(Path(args.scenario).resolve())
    return str(getattr(args, "preset", None) or "kph")


def resolve_launch_file(args: argparse.Namespace) -> dict[str, str]:
    """Set ``args.launch`` from the positional ``FILE`` or ``PACKAGE FILE``; return the
    launch arguments (``NAME:=VALUE``).

    Raises:
        CliError: two launch files, a launch argument without a launch file, or a
            malformed ``NAME:=VALUE``.
    """
    from vbi_ros.launcher import LaunchError, find_launch_file, parse_launch_arguments

    items = list(getattr(args, "launch_arguments", None) or [])
    first = getattr(args, "launch_file", None)
    if first is not None and ":=" in first:
        items.insert(0, first)
        first = None
    if first is not None:
        if args.launch:
            raise CliError(f"give the launch file once: --launch {args.launch} or {first}")
        if not Path(first).is_file() and items and ":=" not in items[0]:
            try:
                args.launch = str(find_launch_file(first, items.pop(0)))
            except LaunchError as exc:
                raise CliError(str(exc)) from None
        else:
            args.launch = first
    if items and not args.launch:
        raise CliError(
            f"launch arguments {items} need a launch file (vbi launch FILE NAME:=VALUE)"
        )
    try:
        return parse_launch_arguments(items)
    except LaunchError as exc:
        raise CliError(str(exc)) from None


def _check_arguments(args: argparse.Namespace) -> None:
    rtf = args.real_time_factor
    if not math.isfinite(rtf) or rtf < 0.0 or rtf > 1000.0:
        raise CliError(f"--real-time-factor {rtf!r} must be in [0, 1000]")
    if args.duration is not None and (not math.isfinite(args.duration) or args.duration <= 0):
        raise CliError(f"--duration {args.duration!r} must be a positive number of seconds")
    if args.grace <= 0.0 or not math.isfinite(args.grace):
        raise CliError(f"--grace {args.grace!r} must be a positive number of seconds")
    port = getattr(args, "foxglove_port", None)
    if port is not None and not 0 <= port <= 65535:
        raise CliError(f"--foxglove-port {port}: a port is 0 (a free one) to 65535")
    estimator_parameters(args)  # an unknown estimator or a bad setting fails here
    for option in ("params", "launch"):
        value = getattr(args, option)
        if value and Path(value).is_dir():
            raise CliError(f"--{option} {value!r}: a directory, not a file")
        if value and not Path(value).is_file():
            raise CliError(f"--{option} {value!r}: no such file")
    if args.record:
        record = Path(args.record)
        if record.exists():
            raise CliError(f"--record {args.record!r} exists already: choose a new directory")
        if not record.resolve().parent.is_dir():
            raise CliError(f"--record {args.record!r}: parent directory does not exist")


def build_graph(
    args: argparse.Namespace, result_file: Path
) -> tuple[list[Any], dict[str, dict[str, Any]]]:
    """Node specs and the per-node parameters of the command-line flags.

    Parameters come in this order, the later winning: the scenario, seed and the graph's
    own defaults (the simulator waits for the estimator's, recorder's and wind node's
    subscriptions to its topics; the estimator writes its result where the command reads it), then
    ``--params FILE``, then the flags ``--real-time-factor``, ``--duration``, ``--record``
    and its recording options, ``--estimator`` and ``--set``.
    """
    from vbi_ros.launcher import NodeSpec, load_description

    recording = record_parameters(args)
    estimator = estimator_parameters(args)
    common: dict[str, Any] = {"scenario": _scenario_source(args)}
    if args.seed is not None:
        common["seed"] = int(args.seed)
    if args.launch:
        specs = load_description(args.launch, getattr(args, "launch_values", None))
        executables = [s.executable for s in specs]
    else:
        names = _node_list(args)
        executables = [NODE_EXECUTABLES[name] for name in names]
    recorders = executables.count("recorder_node")
    consumers = recorders + executables.count("estimator_node")
    # The lateral estimators read /vehicle/anemometer too (a vertical one does not).
    if args.launch:
        vertical = sum(
            1
            for spec in specs
            if spec.executable == "estimator_node"
            and (
                spec.name == "estimator_vertical"
                or any(
                    isinstance(p, dict) and p.get("channel") == "vertical" for p in spec.parameters
                )
            )
        )
    else:
        vertical = int("estimator_vertical" in names)
    lateral = executables.count("estimator_node") - vertical
    defaults: dict[str, dict[str, Any]] = {
        "simulator_node": {
            "min_imu_subscribers": consumers,
            "min_gnss_subscribers": recorders,
            "min_tf_subscribers": recorders,
            "min_anemometer_subscribers": recorders + lateral,
            "min_clock_subscribers": recorders + executables.count("wind_node"),
        },
        "estimator_node": {"result_file": str(result_file)},
    }
    # Parameters that a node gets by its name, after its executable's.
    by_name: dict[str, dict[str, Any]] = {
        "estimator_vertical": {
            "channel": "vertical",
            "result_file": str(vertical_result_file(result_file)),
        }
    }
    if not args.launch:
        files: tuple[str, ...] = (str(Path(args.params).resolve()),) if args.params else ()
        specs = [
            NodeSpec(
                package="vbi_ros",
                executable=NODE_EXECUTABLES[name],
                name=name,
                parameters=(
                    {
                        **common,
                        **defaults.get(NODE_EXECUTABLES[name], {}),
                        **by_name.get(name, {}),
                    },
                    *files,
                ),
                shutdown_on_exit=name == "simulator" or names == [name],
            )
            for name in names
        ]
    else:
        specs = [
            dataclasses.replace(
                s, parameters=({**common, **defaults.get(s.executable, {})}, *s.parameters)
            )
            for s in specs
        ]
        if _foxglove(args) and all(s.executable != "foxglove_node" for s in specs):
            specs.append(NodeSpec(package="vbi_ros", executable="foxglove_node", name="foxglove"))
    values: dict[str, dict[str, Any]] = {}
    for spec in specs:
        extra: dict[str, Any] = {}
        if spec.executable == "simulator_node":
            extra["real_time_factor"] = float(args.real_time_factor)
            if args.duration is not None:
                extra["duration_s"] = float(args.duration)
        elif spec.executable == "recorder_node" and args.record:
            extra["output"] = str(Path(args.record).resolve())
            extra.update(recording)
        elif (
            spec.executable == "foxglove_node" and getattr(args, "foxglove_port", None) is not None
        ):
            extra["port"] = int(args.foxglove_port)
        elif spec.executable == "estimator_node":
            extra.update(estimator)
        if extra:
            values[spec.name] = extra
    return specs, values


def estimator_parameters(args: argparse.Namespace) -> dict[str, Any]:
    """The estimator nodes' parameters of ``--estimator`` and ``--set``.

    Raises:
        CliError: an unknown estimator (one line listing the known ones), a ``--set`` that
            is not KEY=VALUE, or (a built-in) not a field of ``EstimatorConfig``.
    """
    import typing

    from sim_core.identify.plugin import BUILTINS
    from sim_core.identify.tracker import EstimatorConfig
    from vbi_ros.cli.estimators import factory
    from vbi_ros.cli.identify import parse_settings

    name = getattr(args, "estimator", None)
    settings = parse_settings(getattr(args, "set", None) or [])
    if name is not None:
        factory(name)
    if name is None or name in BUILTINS:
        hints = typing.get_type_hints(EstimatorConfig)
        fields = {f.name for f in dataclasses.fields(EstimatorConfig)}
        for key, value in settings.items():
            if key not in fields:
                raise CliError(
                    f"--set {key}: not a setting of the built-in estimator (fields of "
                    f"EstimatorConfig: {', '.join(sorted(fields))})"
                )
            if hints[key] is float and isinstance(value, int) and not isinstance(value, bool):
                settings[key] = float(value)  # a ROS double parameter refuses an integer
    return {**({"estimator": name} if name is not None else {}), **settings}


def vertical_result_file(result_file: Path) -> Path:
    """Where ``estimator_vertical`` writes its result, next to the estimator's."""
    return result_file.with_name(result_file.stem + "_vertical" + result_file.suffix)


def _report(result_file: Path) -> dict[str, Any] | None:
    try:
        data: dict[str, Any] = json.loads(result_file.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    finals = data.get("final_estimates", [])
    peaks = finals[-1]["peaks"] if finals else []
    data["identification"] = classify_against_modes(peaks, data.get("modes", []), data["channel"])
    return data


def _text(
    data: dict[str, Any] | None,
    reason: str,
    record: str | None,
    vertical: dict[str, Any] | None = None,
) -> str:
    lines = [f"graph ended: {reason}"]
    if record:
        lines.append(f"bag: {record}")
    lines += _estimate_lines(data)
    if vertical is not None:
        lines += _estimate_lines(vertical)
    return "\n".join(lines)


def _estimate_lines(data: dict[str, Any] | None) -> list[str]:
    """One estimator's final estimate against the bridge model's nearest modes."""
    lines: list[str] = []
    if data is None or not data.get("final_estimates"):
        lines.append("no final estimate (the test car did not finish a crossing)")
        return lines
    final = data["final_estimates"][-1]
    passes = final.get("passes_combined", 1)
    lines.append(
        f"final {data['channel']} estimate ({passes} pass{'es' if passes != 1 else ''}) "
        "against the bridge model's modes:"
    )
    if not data.get("modes"):
        lines.append("  (no /bridge/modes heard: peaks cannot be matched to modes)")
    lines += classification_lines(data["identification"])
    return lines


def _wall_limit(args: argparse.Namespace, specs: list[Any]) -> float | None:
    """Without a simulator nothing publishes /clock: say why the graph waits, and make
    ``--duration`` wall time."""
    if any(s.executable == "simulator_node" for s in specs):
        return None
    until = (
        f"for --duration {args.duration:g} s of wall time"
        if args.duration is not None
        else "until Ctrl-C (--duration S ends it after S s of wall time)"
    )
    sys.stderr.write(
        "vbi launch: no simulator in the graph: nothing publishes /clock, so the nodes wait "
        f"for it; the graph runs {until}\n"
    )
    sys.stderr.flush()
    return args.duration


def _check_bag(args: argparse.Namespace) -> tuple[bool | None, str | None, str]:
    """Whether the recorded bag was closed; if not, salvage it beside itself.

    Returns ``(complete, salvaged bag or None, message)``; ``complete`` is None without
    ``--record`` or when no bag was created.
    """
    from vbi_ros.bag.errors import BagError
    from vbi_ros.bag.recover import reindex
    from vbi_ros.bag.writer import METADATA_FILE

    if not args.record or not Path(args.record).is_dir():
        return None, None, ""
    bag = Path(args.record)
    if (bag / METADATA_FILE).is_file():
        return True, None, ""
    try:
        result = reindex(bag)
    except BagError as exc:
        return False, None, f"bag {bag} is incomplete and cannot be salvaged ({exc})"
    total = sum(result.counts.values())
    return (
        False,
        str(result.output),
        f"bag {bag} is incomplete (the recorder did not close it); salvaged {total} messages "
        f"into {result.output}",
    )


def _show_arguments(arguments: list[Any]) -> CommandResult:
    """The launch file's arguments, as ``ros2 launch --show-args`` lists them."""
    lines = ["Arguments (pass arguments as '<name>:=<value>'):"]
    if not arguments:
        lines.append("\n  No arguments.")
    for argument in arguments:
        lines.append(f"\n    '{argument.name}':")
        lines.append(f"        {argument.description or 'no description given'}")
        if argument.choices:
            lines.append(f"        Valid choices are: {list(argument.choices)}")
        default = "(required)" if argument.default is None else f"'{argument.default}'"
        lines.append(f"        (default: {default})")
    data = {"arguments": [dataclasses.asdict(a) for a in arguments]}
    return CommandResult(data=data, text="\n".join(lines))


def run(args: argparse.Namespace, scenario: Any, progress: Progress) -> CommandResult:
    """Run the graph until the simulator ends, a node dies, or Ctrl-C."""
    from vbi_ros.launcher import (
        GraphLauncher,
        declared_arguments,
        read_description,
        scratch_folder,
    )

    args.launch_values = resolve_launch_file(args)
    _check_arguments(args)
    if getattr(args, "show_args", False):
        if not args.launch:
            raise CliError("--show-args needs a launch file")
        return _show_arguments(declared_arguments(args.launch))
    if args.launch:
        for name in read_description(args.launch, args.launch_values).unused:
            sys.stderr.write(
                f"vbi launch: launch argument '{name}' is not declared in {args.launch}\n"
            )
    with scratch_folder() as (folder, register):
        result_file = folder / "estimate.json"
        specs, values = build_graph(args, result_file)
        output = sys.stderr if args.json else sys.stdout
        launcher = GraphLauncher(specs, env=dict(os.environ), output=output, grace_s=args.grace)
        wall_limit_s = _wall_limit(args, specs)
        previous = {
            sig: signal.signal(sig, lambda s, _f: launcher.request_stop(signal.Signals(s).name))
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
        }
        progress.note(
            f"starting {', '.join(s.name for s in specs)} (scenario {scenario.name!r}, "
            f"real-time factor {args.real_time_factor:g})"
        )
        try:
            outcome = launcher.run(
                values, wall_limit_s=wall_limit_s, folder=folder, register=register
            )
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        data = _report(result_file)
        vertical = _report(vertical_result_file(result_file))
    # A node killed by a signal reports a negative status; the command exits with 1.
    exit_code = outcome.exit_code if outcome.exit_code >= 0 else 1
    if exit_code != 0:
        sys.stderr.write(f"vbi launch: {outcome.reason}\n")
    complete, salvaged, message = _check_bag(args)
    if message:
        sys.stderr.write(f"vbi launch: {message}\n")
        exit_code = exit_code or 1
    summary = {
        "exit_code": outcome.exit_code,
        "reason": outcome.reason,
        "exit_codes": outcome.exit_codes,
        "bag": str(Path(args.record).resolve()) if args.record else None,
        "bag_complete": complete,
        "salvaged_bag": salvaged,
        "estimate": data,
        "vertical_estimate": vertical,
    }
    return CommandResult(
        data=summary,
        text=_text(data, outcome.reason, args.record, vertical),
        exit_code=exit_code,
    )
