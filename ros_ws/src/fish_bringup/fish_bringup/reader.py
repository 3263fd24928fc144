"""Read bags for offline analysis: decoded messages (mcap_ros2), summaries, clear errors.

A truncated or corrupted bag raises BagError, whose message says what is intact and which
command recovers it, instead of a traceback from deep inside the MCAP reader.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap.stream_reader import MAGIC_SIZE

from fish_bringup.recovery import RECOVER_COMMAND, mcap_file_of, scan

MAGIC = b"\x89MCAP0\r\n"


class BagError(Exception):
    """A bag that cannot be read as it is; the message says what can be recovered."""


@dataclass
class BagMessage:
    """One recorded message; times in ns."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes
    message: Any = None  # decoded (mcap_ros2 dynamic type) when asked for


@dataclass
class TopicInfo:
    name: str
    type: str
    count: int
    metadata: dict[str, str] = field(default_factory=dict)


@dataclass
class BagInfo:
    file: Path
    start_ns: int
    end_ns: int
    message_count: int
    chunk_count: int
    compression: str
    topics: dict[str, TopicInfo]

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) * 1e-9


def _damaged(path, file: Path, what: str) -> BagError:
    report = scan(file)
    return BagError(
        f"{file}: {what}. Readable up to byte {report.stopped_at if report.stopped_at is not None else report.size}"
        f" of {report.size}: {report.describe()} can be recovered with `{RECOVER_COMMAND} {path}`"
    )


def _open(path) -> tuple[Path, Any, Any]:
    try:
        file = mcap_file_of(path)
    except FileNotFoundError as err:
        raise BagError(str(err)) from None
    f = open(file, "rb")  # noqa: SIM115
    size = os.fstat(f.fileno()).st_size
    if size < 2 * MAGIC_SIZE or f.read(MAGIC_SIZE) != MAGIC:
        f.close()
        raise BagError(f"{file}: not an MCAP file (no MCAP magic at the start)")
    f.seek(size - MAGIC_SIZE)
    if f.read(MAGIC_SIZE) != MAGIC:
        f.close()
        raise _damaged(path, file, "the file is truncated or was never closed (no footer)")
    f.seek(0)
    try:
        reader = make_reader(f)
        summary = reader.get_summary()
    except Exception as err:
        f.close()
        raise _damaged(path, file, f"the summary section is unreadable ({type(err).__name__})") from None
    if summary is None:
        f.close()
        raise _damaged(path, file, "the file has no summary section")
    return file, f, (reader, summary)


def bag_info(path: str | os.PathLike) -> BagInfo:
    """Topics, counts and times of a bag (from its summary)."""
    file, f, (reader, summary) = _open(path)
    with f:
        stats = summary.statistics
        counts = stats.channel_message_counts if stats else {}
        topics = {}
        for cid, ch in summary.channels.items():
            schema = summary.schemas.get(ch.schema_id)
            topics[ch.topic] = TopicInfo(ch.topic, schema.name if schema else "", counts.get(cid, 0), dict(ch.metadata))
        comp = sorted({c.compression or "none" for c in summary.chunk_indexes}) or ["none"]
        return BagInfo(
            file,
            stats.message_start_time if stats else 0,
            stats.message_end_time if stats else 0,
            stats.message_count if stats else 0,
            stats.chunk_count if stats else len(summary.chunk_indexes),
            ",".join(comp),
            topics,
        )


def read_messages(
    path: str | os.PathLike, topics: Iterable[str] | None = None, decode: bool = True
) -> Iterator[BagMessage]:
    """Messages of a bag folder or .mcap file in log-time order, decoded unless decode=False."""
    from mcap_ros2.decoder import DecoderFactory

    file, f, (reader, summary) = _open(path)
    factory = DecoderFactory()
    decoders: dict[int, Any] = {}
    wanted = None if topics is None else list(topics)
    with f:
        try:
            for schema, channel, msg in reader.iter_messages(topics=wanted, log_time_order=True):
                decoded = None
                if decode:
                    fn = decoders.get(channel.id)
                    if fn is None:
                        fn = decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
                    decoded = fn(msg.data) if fn else None
                yield BagMessage(
                    channel.topic,
                    schema.name if schema else "",
                    msg.log_time,
                    msg.publish_time,
                    msg.sequence,
                    msg.data,
                    decoded,
                )
        except BagError:
            raise
        except Exception as err:
            raise _damaged(path, file, f"a chunk is unreadable ({type(err).__name__}: {err})") from None
