"""``vbi estimators``: the estimators that ``--estimator NAME`` and ``score.methods`` accept.

The built-in methods and every installed plug-in (entry-point group ``vbi.estimators``,
:mod:`sim_core.identify.plugin`), one line each: name, source (``built-in`` or the
distribution and version that registers it) and the first line of its docstring. A plug-in
can also be named ``module:attribute`` without being installed. JSON (``--json``):
``{"estimators": [{"name", "source", "summary", "channels"}]}``.
"""

from __future__ import annotations

import argparse
from typing import Any

from vbi_ros.cli.common import CliError, CommandResult, Progress

HELP = "list the frequency estimators installed (built-in methods and plug-ins)"
#: The command reads no scenario.
USES_SCENARIO = False


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No arguments of its own."""


def factory(name: str) -> Any:
    """The estimator ``name`` (a built-in, an entry point or ``module:attribute``) for a
    command's ``--estimator``.

    Raises:
        CliError: unknown or not loadable (one line listing the known ones).
    """
    from sim_core.identify.plugin import PluginError, load

    try:
        return load(name)
    except PluginError as exc:
        raise CliError(f"--estimator: {exc}") from None


def run(args: argparse.Namespace, scenario: Any, progress: Progress) -> CommandResult:
    """List them."""
    from sim_core.identify.plugin import BUILTINS, CHANNELS, available, channels_of

    entries = []
    for item in available():
        served: tuple[str, ...] = CHANNELS
        if item.name in BUILTINS:
            served = channels_of(BUILTINS[item.name])
        else:
            try:
                served = channels_of(factory(item.name))
            except CliError:
                served = ()
        entries.append(
            {
                "name": item.name,
                "source": item.source,
                "summary": item.summary,
                "channels": list(served),
            }
        )
    width = max(len(e["name"]) for e in entries)
    source_width = max(len(e["source"]) for e in entries)
    lines = [
        f"{e['name']:{width}s}  {e['source']:{source_width}s}  {e['summary']}" for e in entries
    ]
    return CommandResult(data={"estimators": entries}, text="\n".join(lines))
