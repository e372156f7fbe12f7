"""``vbi score BAG...``: score the estimates recorded in bags against their ``/bridge/modes``.

Any estimator, in any language, that publishes ``vbi_interfaces/msg/FrequencyEstimate``
(``docs/your_estimator.md``, "Scoring a bag") is scored with the campaign's metrics
(:mod:`sim_core.campaign.estimates`): per bag and after each number of passes N (the N-th
final estimate, its ``method`` ending in ``-final``), each of the channel's first two modes'
error of the nearest peak and of the nearest confirmed peak, its detection (a confirmed
peak within ``--hit-fraction``), the confirmed peaks that match no mode of the channel's
kind, and the time to the first confirmation of each mode; over all bags, per N, the
errors' median and 10-90 % band, the detection rate and the share of bags with a false
confirmation. The topic defaults to the built-in estimator node's of the channel
(``/estimator/lateral_frequencies`` or ``/estimator/vertical_frequencies``).

JSON (``--json``): ``{"channel", "topic", "hit_fraction", "bags": [{"bag", ...,
:func:`~sim_core.campaign.estimates.score_stream`'s keys}], "overall":
:func:`~sim_core.campaign.estimates.aggregate`'s}``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vbi_ros import names
from vbi_ros.cli.common import CliError, CommandResult, Progress
from vbi_ros.cli.info import warn

if TYPE_CHECKING:
    from sim_core.campaign.estimates import RecordedEstimate
    from vbi_ros.bag.reader import BagReader

HELP = "score the frequency estimates recorded in bags against their /bridge/modes"
#: The command reads no scenario: the bags hold the truth.
USES_SCENARIO = False
ESTIMATE_TYPE = "vbi_interfaces/msg/FrequencyEstimate"
MODES_TYPE = "vbi_interfaces/msg/ModalFrequencies"
#: Default of ``--hit-fraction``: a confirmed peak within 5 % of a mode detects it
#: (:data:`vbi_ros.results.MATCH_FRACTION`, the estimator benchmark's criterion).
HIT_FRACTION = 0.05
#: ``PeakEstimate.STATUS_CONFIRMED``.
STATUS_CONFIRMED = 1
DEFAULT_TOPICS = {"lateral": names.LATERAL_FREQUENCIES, "vertical": names.VERTICAL_FREQUENCIES}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``BAG...``, ``--topic``, ``--channel``, ``--hit-fraction``."""
    parser.add_argument("bags", nargs="+", metavar="BAG", help="bag directory, .mcap or .db3")
    parser.add_argument(
        "--topic",
        metavar="TOPIC",
        help="the estimates' topic (FrequencyEstimate); default: the built-in estimator's "
        "of the channel",
    )
    parser.add_argument(
        "--channel",
        choices=tuple(DEFAULT_TOPICS),
        default="lateral",
        help="the IMU channel the estimates are of: which modes are scored (default lateral)",
    )
    parser.add_argument(
        "--hit-fraction",
        type=float,
        default=HIT_FRACTION,
        metavar="F",
        help=f"a confirmed peak within F of a mode detects it (default {HIT_FRACTION:g})",
    )


def open_bag(path: str, topic: str) -> BagReader:
    """The bag at ``path``, checked to hold the estimates and the modes.

    Raises:
        CliError: the bag lacks the topic or ``/bridge/modes``, or either holds another
            message type.
        BagError: not a bag.
    """
    from vbi_ros.bag.reader import BagReader

    reader = BagReader(path)
    listed = ", ".join(reader.topics) or "none"
    for name, expected in ((topic, ESTIMATE_TYPE), (names.BRIDGE_MODES, MODES_TYPE)):
        info = reader.topics.get(name)
        if info is None or info.count == 0:
            raise CliError(f"{reader.path}: no {name} messages in the bag (topics: {listed})")
        if info.msgtype != expected:
            raise CliError(f"{reader.path}: topic {name} holds {info.msgtype}, not {expected}")
    return reader


def read_bag(
    reader: BagReader, topic: str, channel: str
) -> tuple[list[RecordedEstimate], list[float], list[str]]:
    """(recorded estimates, the modes' frequencies in Hz, their kinds) of one bag.

    Raises:
        CliError: the estimates are of another channel.
        BagError: a message that does not decode.
    """
    from sim_core.campaign.estimates import RecordedEstimate
    from vbi_ros.conversions import KIND_NAMES, time_to_ns

    warn("score", list(reader.warnings))
    decode = reader.decoder()
    estimates: list[RecordedEstimate] = []
    frequencies: list[float] = []
    kinds: list[str] = []
    for raw in reader.messages(topics=[topic, names.BRIDGE_MODES]):
        msg = decode(raw)
        if raw.topic == names.BRIDGE_MODES:
            frequencies = [float(m.frequency_hz) for m in msg.modes]
            kinds = [KIND_NAMES.get(int(m.kind), "other") for m in msg.modes]
            continue
        if msg.channel and msg.channel != channel:
            raise CliError(
                f"{reader.path}: {topic} holds {msg.channel!r} estimates, not {channel!r} "
                "(--channel)"
            )
        confirmed = tuple(float(p.frequency_hz) for p in msg.peaks if p.status == STATUS_CONFIRMED)
        tentative = tuple(float(p.frequency_hz) for p in msg.peaks if p.status != STATUS_CONFIRMED)
        estimates.append(
            RecordedEstimate(
                stamp_ns=time_to_ns(msg.header.stamp),
                final=str(msg.method).endswith("-final"),
                confirmed_hz=confirmed,
                tentative_hz=tentative,
            )
        )
    return estimates, frequencies, kinds


def run(args: argparse.Namespace, scenario: Any, progress: Progress) -> CommandResult:
    """Read each bag's estimates and modes, score them, and aggregate."""
    from sim_core.campaign.estimates import ScoreError, aggregate, score_stream

    if not 0.0 < args.hit_fraction < 1.0:
        raise CliError(f"--hit-fraction {args.hit_fraction:g}: expected a fraction in (0, 1)")
    topic = args.topic or DEFAULT_TOPICS[args.channel]
    readers = [open_bag(path, topic) for path in args.bags]  # bad input before any work
    scored = []
    for k, (path, reader) in enumerate(zip(args.bags, readers, strict=True), start=1):
        if len(readers) > 1:
            progress.note(f"[{k}/{len(readers)}] {path}")
        estimates, frequencies, kinds = read_bag(reader, topic, args.channel)
        try:
            score = score_stream(estimates, frequencies, kinds, args.channel, args.hit_fraction)
        except ScoreError as exc:
            raise CliError(f"{path}: {exc}") from None
        scored.append({"bag": str(Path(path)), **score})
    overall = aggregate(scored)
    data = {
        "channel": args.channel,
        "topic": topic,
        "hit_fraction": args.hit_fraction,
        "bags": scored,
        "overall": overall,
    }
    return CommandResult(data=data, text="\n".join(_text(data)))


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.2f}%"


def _text(data: dict[str, Any]) -> list[str]:
    hit = 100 * data["hit_fraction"]
    lines = [
        f"{data['channel']} estimates on {data['topic']}; error = |f - f_mode| / f_mode of "
        f"the nearest peak (confirmed: of the nearest confirmed one), detected = a confirmed "
        f"peak within {hit:g} %, false = confirmed peaks matching no {data['channel']} mode"
    ]
    for bag in data["bags"]:
        modes = ", ".join(
            f"{label} {f:.4f} Hz" for label, f in zip(bag["labels"], bag["modes_hz"], strict=True)
        )
        lines.append(
            f"{bag['bag']}: {bag['estimates']} estimates, {bag['finals']} final; modes {modes}"
        )
        head = f"  {'passes':>6s}"
        for label in bag["labels"]:
            head += f" | {label + ' error':>10s} {'confirmed':>10s} {'det':>3s}"
        lines.append(head + " | false")
        for entry in bag["by_passes"]:
            text = f"  {entry['passes']:6d}"
            for j in range(len(bag["labels"])):
                text += (
                    f" | {_pct(entry['errors'][j]):>10s} {_pct(entry['confirmed_errors'][j]):>10s}"
                    f" {'yes' if entry['detected'][j] else 'no':>3s}"
                )
            false = ", ".join(f"{f:.4f}" for f in entry["false_confirmations_hz"])
            lines.append(text + f" | {false + ' Hz' if false else '-'}")
        for label, first in zip(bag["labels"], bag["first_confirmation"], strict=True):
            when = (
                "never"
                if first is None
                else f"at {first['t_s']:.1f} s (during pass {first['pass']})"
            )
            lines.append(f"  {label} first confirmed {when}")
    overall = data["overall"]
    if overall["streams"] > 1:
        lines.append(f"over {overall['streams']} bags (median, 10-90 %):")
        for entry in overall["by_passes"]:
            text = f"  {entry['passes']:6d}"
            for j, label in enumerate(overall["labels"]):
                text += (
                    f" | {label} {_pct(entry['median'][j]):>7s} "
                    f"({_pct(entry['p10'][j])} - {_pct(entry['p90'][j])}) "
                    f"det {100 * entry['detected'][j]:.0f}%"
                )
            lines.append(text + f" | false {100 * entry['false']:.0f}%")
        for label, first in zip(overall["labels"], overall["first_confirmation"], strict=True):
            lines.append(
                f"  {label} first confirmed in {first['confirmed']} of {overall['streams']} bags"
                + (
                    f", median {first['median_s']:.1f} s ({first['p10_s']:.1f} - "
                    f"{first['p90_s']:.1f} s)"
                    if first["confirmed"]
                    else ""
                )
            )
    return lines
