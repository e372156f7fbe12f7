"""Write a rosbag2 directory: ``metadata.yaml`` (version 9) and its MCAP files (ros2 profile).

Each MCAP file holds, per type, a ``ros2msg`` schema with the full definition
(:mod:`vbi_ros.bag.definitions`); per topic a ``cdr`` channel whose metadata carries
``offered_qos_profiles`` (YAML) and ``topic_type_hash``; the messages (serialized CDR, as
received); and at its close the ``rosbag2`` metadata record (``serialized_metadata``: the
bag's metadata as far as it goes) and the summary section, as ``rosbag2_storage_mcap`` writes
them. Chunks are compressed with ``compression`` (``none``, as ``ros2 bag record`` writes
MCAP unless its storage config asks for ``Lz4`` or ``Zstd``; ``lz4``; ``zstd``).

Splitting (rosbag2's sequential writer): the files are ``<bag>_0.mcap``, ``<bag>_1.mcap``,
... A message goes to a new file when the current one holds a message already and either
its size reaches ``max_bag_size_bytes`` (the bytes written plus the uncompressed records of
the open chunk; the summary comes on top) or the message's log time is more than
``max_bag_duration_s`` past the file's first message. Each file is a complete MCAP file on
its own: every schema and channel is registered again in it, so the mcap library reads each
file alone, and the channels' QoS lists are those of ``metadata.yaml``. ``metadata.yaml``
lists the files (``relative_file_paths``) and, under ``files``, each one's path, starting
time, duration and message count.

Crash safety: chunks are bounded (``chunk_size_bytes`` of uncompressed records) and
:meth:`BagWriter.flush` closes the open chunk and flushes it to the file, so a writer that is
killed loses at most what came after its last flush; the files it had closed by a split are
complete (summary, fsync). :func:`vbi_ros.bag.recover.reindex` makes such a bag readable
again. ``metadata.yaml`` is written (atomically) at close only, so its presence marks a bag
that was closed properly.

A write that fails (``ENOSPC``: the disk is full; any ``OSError``) raises
:class:`~vbi_ros.bag.errors.BagWriteError`, which names the file and what it keeps. The file
is cut back to the end of its last complete record (each record goes to the file in one piece
through :class:`_Sink`), so it holds every chunk written before and no torn one: it reads as
a bag whose writer was killed, and ``vbi bag reindex`` completes it. The writer is closed
after that.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer

from vbi_ros.bag import definitions
from vbi_ros.bag import qos as bag_qos
from vbi_ros.bag.errors import BagWriteError

METADATA_FILE = "metadata.yaml"
VERSION = 9
ROS_DISTRO = "jazzy"
LIBRARY = "vbi_ros.bag (mcap python)"
COMPRESSIONS = ("none", "lz4", "zstd")
_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
#: The smallest ``max_bag_size_bytes`` that splits (``rosbag2_storage_mcap``'s minimum).
MIN_SPLIT_SIZE_BYTES = 1024
#: Bytes of a message record besides its data (opcode, length, channel, sequence, times).
_MESSAGE_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8
NS_PER_S = 1_000_000_000


class _Sink:
    """The MCAP file, written record by record: each ``write`` (one record, or a chunk) goes to
    the file whole or raises, and :attr:`good` is the end of the last one that did."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self.good = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        while view:
            done = os.write(self._fd, view)
            view = view[done:]
        self.good += len(data)
        return len(data)

    def tell(self) -> int:
        return self.good

    def flush(self) -> None:
        """Nothing is buffered here (the mcap writer builds each record in memory)."""

    def fileno(self) -> int:
        return self._fd

    def cut(self) -> None:
        """Drop a partly written record: the file ends at the last complete one."""
        os.ftruncate(self._fd, self.good)
        os.lseek(self._fd, self.good, os.SEEK_SET)

    def close(self) -> None:
        os.close(self._fd)


@dataclass
class TopicRecord:
    """One topic of a bag: its type, offered QoS and message count so far.

    ``channel_id`` is the topic's channel in the MCAP file being written.
    """

    name: str
    msgtype: str
    type_hash: str
    offered_qos: list[bag_qos.QosProfile]
    channel_id: int
    count: int = 0
    serialization_format: str = "cdr"


@dataclass
class _Span:
    start_ns: int | None = None
    end_ns: int | None = None

    def add(self, t_ns: int) -> None:
        self.start_ns = t_ns if self.start_ns is None else min(self.start_ns, t_ns)
        self.end_ns = t_ns if self.end_ns is None else max(self.end_ns, t_ns)

    @property
    def duration_ns(self) -> int:
        if self.start_ns is None or self.end_ns is None:
            return 0
        return self.end_ns - self.start_ns


@dataclass
class FileRecord:
    """One MCAP file of a bag: its name, message count and log-time span so far."""

    name: str
    count: int = 0
    span: _Span = field(default_factory=_Span)

    def entry(self) -> dict[str, Any]:
        """Its ``files:`` entry in ``metadata.yaml``."""
        return {
            "path": self.name,
            "starting_time": {"nanoseconds_since_epoch": self.span.start_ns or 0},
            "duration": {"nanoseconds": self.span.duration_ns},
            "message_count": self.count,
        }


def metadata_document(
    files: Sequence[FileRecord],
    topics: Sequence[TopicRecord],
    *,
    custom_data: dict[str, str] | None = None,
) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of an MCAP bag of ``files`` (version 9).

    The compression fields are rosbag2's own (file or message compression, which MCAP
    storage does not use: its chunks carry their compression), so they stay empty.
    """
    span = _Span()
    for record in files:
        for t_ns in (record.span.start_ns, record.span.end_ns):
            if t_ns is not None:
                span.add(t_ns)
    return {
        "version": VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": span.duration_ns},
        "starting_time": {"nanoseconds_since_epoch": span.start_ns or 0},
        "message_count": sum(t.count for t in topics),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msgtype,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": [p.to_v9() for p in t.offered_qos],
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.name for f in files],
        "files": [f.entry() for f in files],
        "custom_data": dict(custom_data or {}),
        "ros_distro": ROS_DISTRO,
    }


def write_metadata_file(folder: Path, document: dict[str, Any]) -> Path:
    """Write ``metadata.yaml`` atomically (temporary file, fsync, rename)."""
    path = folder / METADATA_FILE
    tmp = folder / f".{METADATA_FILE}.tmp"
    text = yaml.safe_dump({"rosbag2_bagfile_information": document}, sort_keys=False)
    with tmp.open("w", encoding="utf-8") as stream:
        stream.write(text)
        stream.flush()
        os.fsync(stream.fileno())
    tmp.replace(path)
    return path


def file_name(bag: Path, index: int) -> str:
    """The name of the bag's MCAP file ``index``: ``<bag>_<index>.mcap`` (rosbag2's)."""
    return f"{bag.name}_{index}.mcap"


@dataclass
class BagWriter:
    """Write one rosbag2 MCAP bag into the new directory ``path``.

    Args:
        path: bag directory; must not exist yet (its parent is created).
        chunk_size_bytes: a chunk is closed when its records exceed this size.
        compression: chunk compression: ``none`` (``ros2 bag record``'s MCAP default),
            ``lz4`` or ``zstd``.
        max_bag_size_bytes: start a new file when the current one reaches this size
            (0: never; else at least :data:`MIN_SPLIT_SIZE_BYTES`).
        max_bag_duration_s: start a new file at a message more than this past the current
            file's first message, in log time [s] (0: never).
        custom_data: string pairs stored as ``custom_data`` in the metadata.

    Raises:
        BagWriteError: ``path`` exists, the file cannot be created, or an option is invalid.
    """

    path: Path
    chunk_size_bytes: int = 256 * 1024
    compression: str = "none"
    max_bag_size_bytes: int = 0
    max_bag_duration_s: float = 0.0
    custom_data: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        if self.compression not in _COMPRESSION:
            raise BagWriteError(f"compression '{self.compression}': use one of {COMPRESSIONS}")
        if self.chunk_size_bytes < 1024:
            raise BagWriteError(f"chunk_size_bytes = {self.chunk_size_bytes} is below 1024")
        if self.max_bag_size_bytes != 0 and self.max_bag_size_bytes < MIN_SPLIT_SIZE_BYTES:
            raise BagWriteError(
                f"max_bag_size_bytes = {self.max_bag_size_bytes}: 0 (no split) or at least "
                f"{MIN_SPLIT_SIZE_BYTES}"
            )
        if not 0.0 <= self.max_bag_duration_s < 1e9:  # also refuses NaN
            raise BagWriteError(
                f"max_bag_duration_s = {self.max_bag_duration_s}: 0 (no split) or a positive "
                "number of seconds"
            )
        if self.path.exists():
            raise BagWriteError(f"{self.path}: exists already; a bag is never overwritten")
        self._max_duration_ns = round(self.max_bag_duration_s * NS_PER_S)
        self._definitions: dict[str, str] = {}
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicRecord] = {}
        self.files: list[FileRecord] = []
        self._closed = False
        #: Messages in the bag and the log time they reach, at the last complete flush.
        self._flushed: tuple[int, int | None] = (0, None)
        try:
            self.path.mkdir(parents=True)
        except OSError as exc:
            raise BagWriteError(f"{self.path}: cannot create the bag ({exc.strerror})") from None
        self._open_file()

    @property
    def file_path(self) -> Path:
        """The MCAP file being written (the last one)."""
        return self.path / self.files[-1].name

    @property
    def file_paths(self) -> list[Path]:
        """Every MCAP file of the bag, in order."""
        return [self.path / f.name for f in self.files]

    @property
    def message_count(self) -> int:
        """Messages written so far, all topics."""
        return sum(t.count for t in self.topics.values())

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    def _open_file(self) -> None:
        """Start the next MCAP file and register every known schema and channel in it."""
        record = FileRecord(file_name(self.path, len(self.files)))
        self.files.append(record)
        try:
            self._stream = _Sink(self.path / record.name)
        except OSError as exc:
            self._closed = True
            raise BagWriteError(
                f"{self.path / record.name}: cannot create the file ({exc.strerror or exc})"
            ) from None
        self._pending = 0
        self._seen_size = 0
        try:
            self._writer = Writer(
                self._stream,  # type: ignore[arg-type]
                chunk_size=self.chunk_size_bytes,
                compression=_COMPRESSION[self.compression],
            )
            self._writer.start(profile="ros2", library=LIBRARY)
            self._schemas = {}
            for topic in self.topics.values():
                topic.channel_id = self._register(topic)
            self._writer.flush()
        except OSError as exc:
            raise self._failed(exc) from None

    def _register(self, topic: TopicRecord) -> int:
        """Register the topic's schema (once per file) and its channel; the channel id."""
        if topic.msgtype not in self._schemas:
            self._schemas[topic.msgtype] = self._writer.register_schema(
                name=topic.msgtype,
                encoding="ros2msg",
                data=self._definitions[topic.msgtype].encode("utf-8"),
            )
        return self._writer.register_channel(
            topic=topic.name,
            message_encoding="cdr",
            schema_id=self._schemas[topic.msgtype],
            metadata={
                "offered_qos_profiles": bag_qos.dump(topic.offered_qos),
                "topic_type_hash": topic.type_hash,
            },
        )

    def add_topic(
        self,
        name: str,
        msgtype: str,
        *,
        offered_qos: Sequence[bag_qos.QosProfile] = (),
        type_hash: str | None = None,
        definition: str | None = None,
    ) -> TopicRecord:
        """Register a topic (once); its schema is written with the first topic of its type.

        Args:
            name: topic name.
            msgtype: ``pkg/msg/Name``.
            offered_qos: the publishers' offered QoS profiles.
            type_hash: RIHS01 hash (default: computed from the definition).
            definition: full ros2msg definition (default: :mod:`~vbi_ros.bag.definitions`).

        Raises:
            BagWriteError: the topic is registered already with another type.
            DefinitionError: the type has no definition.
        """
        self._check_open()
        msgtype = definitions.full_name(msgtype)
        known = self.topics.get(name)
        if known is not None:
            if known.msgtype != msgtype:
                raise BagWriteError(f"topic {name}: registered as {known.msgtype}, not {msgtype}")
            return known
        if msgtype not in self._definitions:
            self._definitions[msgtype] = definition or definitions.message_definition(msgtype)
        digest = type_hash or definitions.type_hash(msgtype)
        record = TopicRecord(name, msgtype, digest, list(offered_qos), 0)
        record.channel_id = self._register(record)
        self.topics[name] = record
        return record

    def _size(self) -> int:
        """Bytes of the current file: written, plus the records of the open chunk."""
        if self._stream.good != self._seen_size:  # a chunk went to the file
            self._seen_size = self._stream.good
            self._pending = 0
        return self._stream.good + self._pending

    def _should_split(self, log_time_ns: int) -> bool:
        current = self.files[-1]
        if current.count == 0:
            return False
        if self.max_bag_size_bytes and self._size() >= self.max_bag_size_bytes:
            return True
        start = current.span.start_ns
        return bool(
            self._max_duration_ns
            and start is not None
            and log_time_ns - start > self._max_duration_ns
        )

    def split(self) -> None:
        """Close the current file (metadata record, summary) and go on in the next one."""
        self._check_open()
        self._finish_file()
        self._open_file()

    def write(
        self, topic: str, log_time_ns: int, data: bytes, publish_time_ns: int | None = None
    ) -> None:
        """Append one serialized message of a registered topic, logged at ``log_time_ns``
        (in a new file first if the current one is full, see the module's docstring)."""
        self._check_open()
        record = self.topics.get(topic)
        if record is None:
            raise BagWriteError(f"topic {topic}: not registered with add_topic")
        if self._should_split(log_time_ns):
            self.split()
        try:
            self._writer.add_message(
                channel_id=record.channel_id,
                log_time=log_time_ns,
                data=bytes(data),
                publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
                sequence=record.count,
            )
        except OSError as exc:
            raise self._failed(exc) from None
        self._pending += len(data) + _MESSAGE_OVERHEAD
        record.count += 1
        current = self.files[-1]
        current.count += 1
        current.span.add(log_time_ns)

    def flush(self) -> None:
        """Close the open chunk and push everything to the file (what a crash keeps)."""
        self._check_open()
        try:
            self._writer.flush()
            os.fsync(self._stream.fileno())
        except OSError as exc:
            raise self._failed(exc) from None
        self._flushed = (self.message_count, self._end_ns())

    def _end_ns(self) -> int | None:
        ends = [f.span.end_ns for f in self.files if f.span.end_ns is not None]
        return max(ends) if ends else None

    def _failed(self, exc: OSError) -> BagWriteError:
        """Cut the file back to its last complete record and close it; the error to raise."""
        with contextlib.suppress(OSError):
            self._stream.cut()
            os.fsync(self._stream.fileno())
        with contextlib.suppress(OSError):
            self._stream.close()
        self._closed = True
        count, end_ns = self._flushed
        until = f", up to log time {end_ns / 1e9:.3f} s" if end_ns is not None else ""
        earlier = (
            f"; the bag's {len(self.files) - 1} earlier file(s) are complete"
            if len(self.files) > 1
            else ""
        )
        return BagWriteError(
            f"{self.file_path}: cannot write ({exc.strerror or exc}); the file keeps its "
            f"complete chunks (at least the {count} messages flushed{until}), without a "
            f"summary{earlier} (`vbi bag reindex {self.path} -o NEW` completes it)"
        )

    def metadata(self) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` mapping for what is written so far."""
        return metadata_document(
            self.files, list(self.topics.values()), custom_data=self.custom_data
        )

    def _finish_file(self) -> None:
        """The current file's ``rosbag2`` metadata record, summary and footer; fsync, close."""
        try:
            self._writer.add_metadata(
                "rosbag2",
                {
                    "serialized_metadata": yaml.safe_dump(self.metadata(), sort_keys=False),
                    "ROS_DISTRO": ROS_DISTRO,
                },
            )
            self._writer.finish()
            os.fsync(self._stream.fileno())
        except OSError as exc:
            raise self._failed(exc) from None
        self._stream.close()

    def close(self) -> None:
        """Finish the MCAP file (metadata record, summary, footer) and write metadata.yaml."""
        if self._closed:
            return
        self._finish_file()
        self._closed = True
        try:
            write_metadata_file(self.path, self.metadata())
        except OSError as exc:
            with contextlib.suppress(OSError):
                (self.path / f".{METADATA_FILE}.tmp").unlink()
            raise BagWriteError(
                f"{self.path}: the MCAP files are complete, but {METADATA_FILE} cannot be "
                f"written ({exc.strerror or exc}); `vbi bag reindex` rebuilds it"
            ) from None

    def _check_open(self) -> None:
        if self._closed:
            raise BagWriteError(f"{self.path}: the bag is closed")
