"""Make a bag whose writer was killed readable again: salvage into a new, complete bag.

The input is never modified. Every message of every complete chunk of the damaged MCAP file
that passes its CRC check (see :class:`~vbi_ros.bag.reader.BagReader`; a damaged chunk is
dropped, with a warning that names it) is copied, with the recorded schemas, offered
QoS and type hashes, into a new bag directory that has its summary, its ``rosbag2``
metadata record and ``metadata.yaml`` (what ``ros2 bag reindex`` and ``mcap recover`` do
for their halves of the job). A split bag (an unclosed one: every ``.mcap`` file of its
directory, in index order) is copied into one file; the chunks keep the input's
compression. An sqlite3 bag is copied into an MCAP one.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from vbi_ros.bag.errors import BagWriteError
from vbi_ros.bag.reader import BagReader, TopicInfo
from vbi_ros.bag.writer import COMPRESSIONS, BagWriter


@dataclass(frozen=True)
class ReindexResult:
    """What a reindex produced: the new bag, its message counts, what was wrong."""

    output: Path
    counts: dict[str, int]
    warnings: tuple[str, ...]
    was_complete: bool


def _add_topics(writer: BagWriter, topics: Iterable[TopicInfo]) -> None:
    """Register the topics of a read bag in a new one, with their schemas, QoS and hashes."""
    for topic in topics:
        writer.add_topic(
            topic.name,
            topic.msgtype,
            offered_qos=topic.offered_qos,
            type_hash=topic.type_hash or None,
            definition=topic.definition or None,
        )


def _result(target: Path, writer: BagWriter, reader: BagReader) -> ReindexResult:
    return ReindexResult(
        output=target,
        counts={name: t.count for name, t in writer.topics.items()},
        warnings=tuple(reader.warnings),
        was_complete=reader.complete,
    )


def default_output(path: Path) -> Path:
    """``<bag>_reindexed`` beside the bag (beside the file for a bare ``.mcap``)."""
    base = path.with_suffix("") if path.is_file() else path
    return base.parent / f"{base.name}_reindexed"


def reindex(path: str | Path, output: str | Path | None = None) -> ReindexResult:
    """Copy what can be read of the bag at ``path`` into the new bag ``output``.

    Raises:
        BagError: nothing can be read (not MCAP, truncated before any topic, ...).
        BagWriteError: ``output`` exists or cannot be created.
    """
    source = Path(path)
    reader = BagReader(source, drop_damaged=True)
    target = Path(output) if output is not None else default_output(source)
    if target.resolve() == source.resolve():
        raise BagWriteError(f"{target}: the output must differ from the input bag")
    custom = reader.metadata.get("custom_data") or {}
    writer = BagWriter(
        target,
        compression=reader.compression if reader.compression in COMPRESSIONS else "none",
        custom_data={str(k): str(v) for k, v in dict(custom).items()},
    )
    try:
        _add_topics(writer, reader.topics.values())
        for message in reader.messages():
            writer.write(message.topic, message.log_time_ns, message.data)
    finally:
        writer.close()
    return _result(target, writer, reader)


#: First lines of the definitions whose messages begin with a stamp (``std_msgs/Header`` or
#: ``builtin_interfaces/Time``): in CDR the stamp's sec (int32) and nanosec (uint32) follow the
#: 4-byte encapsulation header.
_STAMP_FIRST = ("std_msgs/Header ", "builtin_interfaces/Time ")


def _first_field(text: str) -> str:
    """The first field of a message definition (constants, ``TYPE NAME=VALUE``, are not
    fields: they take no bytes)."""
    for line in text.splitlines():
        field = line.split("#", 1)[0].strip()
        if field and "=" not in field:
            return field
    return ""


def stamp_offset(definition: str) -> int | None:
    """Where a message's leading stamp begins in its CDR bytes: 4 (after the encapsulation)
    when it begins with a ``Header`` or ``Time``; 8 (after the sequence's length too) when
    its first field is an unbounded sequence of such messages (``tf2_msgs/TFMessage``,
    ``visualization_msgs/MarkerArray``: the first element's stamp); None otherwise."""
    sections = definition.split("=" * 80)
    first = _first_field(sections[0])
    if first.startswith(_STAMP_FIRST):
        return 4
    element = first.split(" ", 1)[0]
    if not element.endswith("[]"):
        return None
    name = element[:-2]
    for section in sections[1:]:
        header, _, body = section.strip().partition("\n")
        declared = header.removeprefix("MSG: ")
        if declared == name or declared.split("/")[-1] == name.split("/")[-1]:
            return 8 if _first_field(body).startswith(_STAMP_FIRST) else None
    return None


def message_stamp_ns(data: bytes, offset: int = 4) -> int | None:
    """The stamp at ``offset`` of a little-endian CDR message, ns (None if it cannot be
    read, or a sequence's first element is missing)."""
    if len(data) < offset + 8 or data[1] != 0x01:  # encapsulation CDR_LE
        return None
    if offset == 8 and int.from_bytes(data[4:8], "little") == 0:
        return None
    sec = int.from_bytes(data[offset : offset + 4], "little", signed=True)
    nanosec = int.from_bytes(data[offset + 4 : offset + 8], "little", signed=False)
    if sec < 0 or nanosec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec


def canonical_copy(
    path: str | Path,
    output: str | Path,
    *,
    exclude_topics: tuple[str, ...] = (),
    compression: str = "zstd",
) -> ReindexResult:
    """A copy of a bag whose bytes depend only on its messages, not on the run's timing.

    A live recording logs each message at its receive time under ``/clock``, which varies with
    delivery order from run to run. The copy logs every message that begins with a stamp
    (``Header`` or ``Time``, or a sequence of such messages such as ``/tf``: its first
    element's; :func:`stamp_offset`) at that stamp, keeps the recorded log time of the others, and
    writes the messages sorted by (log time, topic, recorded order). Each message is decoded
    and encoded again (rosbags' CDR serializer, the bag's own schemas): rclpy's serializer
    leaves the alignment padding between fields (e.g. after a ``uint8``) uninitialised, so two
    runs that publish the same values could differ in those bytes; the copy zeroes them and
    changes nothing else. The same scenario and seed then give the same bag, byte for byte
    (``make bag``). ``exclude_topics`` are left out (e.g. ``/diagnostics``, whose values are
    wall-clock measurements). Chunks are compressed with ``compression`` (zstd: the
    committed sample bags stay small).

    Raises:
        BagError: the input cannot be read. BagWriteError: ``output`` exists.
    """
    source = Path(path)
    reader = BagReader(source)
    target = Path(output)
    if target.resolve() == source.resolve():
        raise BagWriteError(f"{target}: the output must differ from the input bag")
    topics = sorted(
        (t for t in reader.topics.values() if t.name not in exclude_topics), key=lambda t: t.name
    )
    offsets = {t.name: stamp_offset(t.definition) for t in topics}
    stamped = {name: offset for name, offset in offsets.items() if offset is not None}
    keep = {t.name for t in topics}
    decode = reader.decoder()
    store = reader.typestore()
    msgtypes = {t.name: t.msgtype for t in topics}
    rows = []
    for order, message in enumerate(reader.messages()):
        if message.topic not in keep:
            continue
        t_ns = message.log_time_ns
        if message.topic in stamped:
            stamp = message_stamp_ns(bytes(message.data), stamped[message.topic])
            t_ns = t_ns if stamp is None else stamp
        data = bytes(store.serialize_cdr(decode(message), msgtypes[message.topic]))
        rows.append((t_ns, message.topic, order, data))
    rows.sort(key=lambda row: row[:3])
    writer = BagWriter(target, compression=compression)
    try:
        _add_topics(writer, topics)
        for t_ns, topic_name, _, data in rows:
            writer.write(topic_name, t_ns, data)
    finally:
        writer.close()
    return _result(target, writer, reader)
