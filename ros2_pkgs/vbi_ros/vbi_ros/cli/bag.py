"""``vbi bag reindex BAG [-o OUT]``: make a bag whose writer was killed readable again;
``vbi bag canonical BAG -o OUT [--exclude-topics ...]``: a copy whose bytes depend only on its
messages (stamps as log times, sorted), so that ``make bag`` is reproducible.

The damaged bag is never modified; what can be read of it (every complete chunk) is copied
into the new bag ``OUT`` (default ``<BAG>_reindexed``), with summary, ``rosbag2`` metadata
record and ``metadata.yaml``. JSON (``--json``): ``{"input", "output", "was_complete",
"messages", "counts": {topic: n}, "warnings": [...]}``.
"""

from __future__ import annotations

import argparse
import contextlib
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from vbi_ros.cli.common import CliError, CommandResult, Progress
from vbi_ros.cli.info import warn

HELP = "bag maintenance: reindex a bag whose writer was killed"
#: The command reads no scenario: without --preset, --scenario or --seed none is loaded.
USES_SCENARIO = False


@contextlib.contextmanager
def _whole_or_nothing(target: Path) -> Iterator[None]:
    """Remove the new bag ``target`` if writing it fails (a full disk, an I/O error), so
    that no half-written bag is left to pass for a whole one; the input is never touched.

    Raises:
        CliError: the write failed with an ``OSError``; the message names ``target``.
    """
    existed = target.exists()
    try:
        yield
    except OSError as exc:
        if not existed:
            shutil.rmtree(target, ignore_errors=True)
        raise CliError(
            f"{target}: cannot write the bag ({exc.strerror or exc}); nothing was kept"
        ) from None
    except BaseException:
        if not existed:
            shutil.rmtree(target, ignore_errors=True)
        raise


def add_subcommands(
    parser: argparse.ArgumentParser, add_common: Callable[[argparse.ArgumentParser], None]
) -> None:
    """``reindex`` (alias ``recover``) and ``canonical``."""
    sub = parser.add_subparsers(dest="bag_command", metavar="ACTION", required=True)
    action = sub.add_parser(
        "reindex",
        aliases=["recover"],
        help="salvage a damaged bag into a new, complete one",
        description="salvage a damaged bag into a new, complete one (the input is kept)",
    )
    action.add_argument("bag", metavar="BAG", help="bag directory, .mcap or .db3 file")
    action.add_argument(
        "-o", "--output", metavar="OUT", help="new bag directory (default: <BAG>_reindexed)"
    )
    add_common(action)
    action.set_defaults(run=run_reindex)
    canon = sub.add_parser(
        "canonical",
        help="copy a bag with stamps as log times, sorted: bytes that depend only on messages",
        description="copy a bag so that its bytes depend only on its messages: each stamped "
        "message logged at its stamp, all sorted by (time, topic, recorded order)",
    )
    canon.add_argument("bag", metavar="BAG", help="bag directory, .mcap or .db3 file")
    canon.add_argument("-o", "--output", metavar="OUT", required=True, help="new bag directory")
    canon.add_argument(
        "--exclude-topics", nargs="+", default=[], metavar="TOPIC", help="topics to leave out"
    )
    add_common(canon)
    canon.set_defaults(run=run_canonical)


def run_canonical(args: argparse.Namespace, scenario: Any, progress: Progress) -> CommandResult:
    """Write the canonical copy of ``args.bag`` to ``args.output``."""
    from vbi_ros.bag.recover import canonical_copy

    with _whole_or_nothing(Path(args.output)):
        result = canonical_copy(args.bag, args.output, exclude_topics=tuple(args.exclude_topics))
    warn("bag canonical", list(result.warnings))
    total = sum(result.counts.values())
    data = {
        "input": str(args.bag),
        "output": str(result.output),
        "messages": total,
        "counts": result.counts,
        "warnings": list(result.warnings),
    }
    return CommandResult(data=data, text=f"wrote {result.output}: {total} messages")


def run_reindex(args: argparse.Namespace, scenario: Any, progress: Progress) -> CommandResult:
    """Salvage ``args.bag`` into ``args.output``."""
    from vbi_ros.bag.recover import default_output, reindex

    target = Path(args.output) if args.output else default_output(Path(args.bag))
    with _whole_or_nothing(target):
        result = reindex(args.bag, target)
    warn("bag reindex", list(result.warnings))
    total = sum(result.counts.values())
    data = {
        "input": str(args.bag),
        "output": str(result.output),
        "was_complete": result.was_complete,
        "messages": total,
        "counts": result.counts,
        "warnings": list(result.warnings),
    }
    lines = [f"wrote {result.output}: {total} messages"]
    lines += [f"  {topic}: {count}" for topic, count in result.counts.items()]
    return CommandResult(data=data, text="\n".join(lines))
