"""The ``vbi`` command: one entry point for the physics, the node graph and the bags.

Every subcommand takes ``--preset NAME`` or ``--scenario FILE``, prints a human summary (or
one JSON object on stdout with ``--json``), shows progress of long work on stderr, and ends
bad input with one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any

from vbi_ros.cli.common import CliError, CommandResult, Progress

# Name -> (module, one-line help used when the module is not part of this build).
COMMANDS: dict[str, tuple[str, str]] = {
    "modes": ("vbi_ros.cli.modes", "natural frequencies and mode kinds of the bridge model"),
    "wind": ("vbi_ros.cli.wind", "simulate the stochastic wind field along the deck"),
    "simulate": ("vbi_ros.cli.simulate", "run a test-car crossing offline, without ROS"),
    "launch": ("vbi_ros.cli.launch", "start the ROS 2 node graph"),
    "play": ("vbi_ros.cli.play", "replay a bag with /clock"),
    "identify": ("vbi_ros.cli.identify", "identify the bridge's frequencies offline from a bag"),
    "score": ("vbi_ros.cli.score", "score the estimates recorded in bags against /bridge/modes"),
    "compare": ("vbi_ros.cli.compare", "compare two campaigns' frequencies: shift, significance"),
    "info": ("vbi_ros.cli.info", "topics, types, counts and duration of a bag"),
    "bag": ("vbi_ros.cli.bag", "bag maintenance: reindex a bag whose writer was killed"),
    "plot": ("vbi_ros.cli.plot", "draw figures to PNG (modes, wind, simulate)"),
    "topic": ("vbi_ros.cli.topic", "list, echo and measure the rate of the live graph's topics"),
    "param": ("vbi_ros.cli.param", "get, set and list a live node's parameters"),
    "campaign": ("vbi_ros.cli.campaign", "Monte Carlo campaign of offline runs on Dask"),
    "estimators": ("vbi_ros.cli.estimators", "list the frequency estimators installed"),
}

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse with the project's bad-input convention: one line, exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """The options every subcommand shares: which scenario, which seed, which output form."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--preset", metavar="NAME", help="built-in scenario: kph (default), yang2004"
    )
    group.add_argument("--scenario", metavar="FILE", help="scenario file (.toml or .yaml)")
    parser.add_argument("--seed", type=int, metavar="N", help="override the scenario's seed")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("--quiet", action="store_true", help="no progress output on stderr")


def resolve_scenario(args: argparse.Namespace) -> Any:
    """The scenario that ``--preset``/``--scenario``/``--seed`` name (default: ``kph``)."""
    from sim_core import scenario as scenario_module

    if getattr(args, "scenario", None) is not None:
        scenario = scenario_module.load(args.scenario)
    else:
        name = getattr(args, "preset", None)
        scenario = scenario_module.preset("kph" if name is None else name)
    seed = getattr(args, "seed", None)
    if seed is not None:
        if not 0 <= seed <= scenario_module.SEED_MAX:
            raise CliError(
                f"--seed {seed} is out of range (0 to {scenario_module.SEED_MAX}, an int64 "
                "as ROS parameters take it)"
            )
        scenario = scenario.replace(seed=seed)
    return scenario


def _needs_scenario(module: ModuleType, args: argparse.Namespace) -> bool:
    """Whether to load the scenario: the command reads one (every command but those whose
    module sets ``USES_SCENARIO = False``: bag tools), or one was named (then it is checked).

    Loading a scenario imports the physics (numpy, scipy); ``vbi info BAG`` does without.
    """
    if getattr(module, "USES_SCENARIO", True):
        return True
    return any(getattr(args, name, None) is not None for name in ("preset", "scenario", "seed"))


def _load(module_name: str) -> ModuleType | None:
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name == module_name:
            return None
        raise


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, ModuleType | None]]:
    """The argument parser and the command modules present in this installation."""
    parser = _Parser(
        prog="vbi",
        description=(
            "Drive-by (indirect) frequency identification of a cable-stayed bridge in cross "
            "winds (Yau et al.), emulated live on ROS 2."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    modules: dict[str, ModuleType | None] = {}
    for name, (module_name, fallback_help) in COMMANDS.items():
        module = _load(module_name)
        modules[name] = module
        help_text = getattr(module, "HELP", fallback_help)
        if module is None:
            help_text = f"{fallback_help} (not in this version)"
        command = sub.add_parser(name, help=help_text, description=help_text)
        if module is not None:
            if hasattr(module, "add_subcommands"):
                module.add_subcommands(command, add_scenario_arguments)
            else:
                module.add_arguments(command)
                add_scenario_arguments(command)
    return parser, modules


def _emit(result: CommandResult, as_json: bool) -> int:
    if not result.data and not result.text:  # a command that streamed its output (vbi topic)
        return result.exit_code
    if as_json:
        sys.stdout.write(json.dumps(result.data, sort_keys=False, allow_nan=False) + "\n")
    elif result.text:
        sys.stdout.write(result.text.rstrip("\n") + "\n")
    sys.stdout.flush()
    return result.exit_code


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``vbi`` command; return its exit status."""
    from sim_core.errors import SimCoreError

    parser, modules = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    module = modules[args.command]
    if module is None:
        sys.stderr.write(f"vbi {args.command}: not available in this version of vbi\n")
        return EXIT_BAD_INPUT
    run = getattr(args, "run", None) or module.run
    progress = Progress(quiet=bool(getattr(args, "quiet", False)))
    try:
        scenario = resolve_scenario(args) if _needs_scenario(module, args) else None
        result = run(args, scenario, progress)
        return _emit(result, bool(getattr(args, "json", False)))
    except (CliError, SimCoreError) as exc:
        sys.stderr.write(f"vbi {args.command}: {exc}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write(f"vbi {args.command}: interrupted\n")
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
