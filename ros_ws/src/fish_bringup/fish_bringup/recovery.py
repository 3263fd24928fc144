"""Salvage what a killed or damaged recording still holds, and rewrite it as a valid bag.

A recorder killed with SIGKILL leaves an MCAP file without summary or footer, and a bag folder
without metadata.yaml. Every chunk it completed is on disk (fish_bringup.bag writes chunks
through); `scan` reads records in order until the first unreadable one, skipping chunks whose
data are corrupt, and `recover` writes the messages of every intact chunk into a new bag.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

RECOVER_COMMAND = "ros2run fish_bringup bag_recover"


@dataclass
class ScanReport:
    """What a sequential read of an MCAP file found."""

    file: Path
    size: int = 0
    complete: bool = False  # footer and closing magic present
    chunks_ok: int = 0
    chunks_bad: int = 0
    messages: int = 0
    topics: Counter = field(default_factory=Counter)
    stopped_at: int | None = None  # byte offset of the first unreadable record
    error: str = ""
    channels: dict[int, str] = field(default_factory=dict, repr=False)

    def describe(self) -> str:
        what = f"{self.chunks_ok} complete chunk(s) with {self.messages} message(s) on {len(self.topics)} topic(s)"
        if self.chunks_bad:
            what += f" ({self.chunks_bad} corrupt chunk(s) skipped)"
        return what


def mcap_file_of(path: str | os.PathLike) -> Path:
    """The MCAP file of a bag folder (from metadata.yaml, else its single .mcap), or the file itself."""
    p = Path(path)
    if p.is_dir():
        meta = p / "metadata.yaml"
        if meta.is_file():
            import yaml

            try:
                info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
                return p / info["relative_file_paths"][0]
            except (KeyError, IndexError, TypeError, yaml.YAMLError):
                pass
        files = sorted(p.glob("*.mcap"))
        if len(files) != 1:
            raise FileNotFoundError(f"{p}: expected one .mcap file in the bag folder, found {len(files)}")
        return files[0]
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such bag")
    return p


class _Counting:
    """A read-only file wrapper that knows how far a reader got."""

    def __init__(self, f):
        self.f = f

    def read(self, n=-1):
        return self.f.read(n)

    def tell(self):
        return self.f.tell()


def iter_records(path: str | os.PathLike, report: ScanReport) -> Iterator[Schema | Channel | Message]:
    """Schemas, channels and messages of every readable chunk, in file order; fills report."""
    file = mcap_file_of(path)
    report.file = file
    report.size = file.stat().st_size
    with open(file, "rb") as f:
        reader = StreamReader(_Counting(f), emit_chunks=True, record_size_limit=max(report.size, 1))
        records = reader.records
        while True:
            start = f.tell()
            try:
                record = next(records)
            except StopIteration:
                break
            except Exception as err:  # truncated or garbled record: nothing after it can be trusted
                report.stopped_at = start
                report.error = f"{type(err).__name__}: {err}" if str(err) else type(err).__name__
                break
            if isinstance(record, Chunk):
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except Exception:
                    report.chunks_bad += 1
                    continue
                report.chunks_ok += 1
                yield from _count(inner, report)
            elif isinstance(record, Schema | Channel | Message):
                yield from _count([record], report)
            elif isinstance(record, Footer):
                report.complete = True


def _count(records, report: ScanReport):
    channels = report.channels
    for r in records:
        if isinstance(r, Channel):
            channels[r.id] = r.topic
        elif isinstance(r, Message):
            report.messages += 1
            report.topics[channels.get(r.channel_id, f"channel {r.channel_id}")] += 1
        yield r


def scan(path: str | os.PathLike) -> ScanReport:
    """Read the whole file sequentially and report what is intact."""
    report = ScanReport(file=Path(path))
    for _ in iter_records(path, report):
        pass
    return report


def recover(path: str | os.PathLike, output: str | os.PathLike | None = None) -> tuple[ScanReport, Path]:
    """Rewrite every intact chunk of a bag into a valid bag folder.

    Without ``output`` the bag is repaired in place: the damaged file is kept beside it as
    ``<file>.damaged`` and metadata.yaml is written. Returns the scan report and the new folder.
    """
    from fish_bringup.bag import BagWriter, bag_file_name
    from fish_bringup.qos import qos_list_from_yaml

    src = mcap_file_of(path)
    in_place = output is None
    if in_place:
        folder = src.parent if Path(path).is_dir() else src.with_suffix("")
        target = folder.with_name(folder.name + ".recovering")
        name = bag_file_name(folder)
    else:
        folder = target = Path(output)
        name = None
    report = ScanReport(file=src)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    cids: dict[int, int] = {}
    writer = BagWriter(target, file_name=name)
    try:
        for r in iter_records(src, report):
            if isinstance(r, Schema):
                schemas[r.id] = r
            elif isinstance(r, Channel):
                channels[r.id] = r
            elif isinstance(r, Message):
                if r.channel_id not in cids:
                    ch = channels[r.channel_id]
                    schema = schemas[ch.schema_id]
                    offered = qos_list_from_yaml(ch.metadata.get("offered_qos_profiles", ""))
                    cids[r.channel_id] = writer.add_topic(
                        ch.topic,
                        schema.name,
                        offered,
                        ch.metadata.get("topic_type_hash", ""),
                        schema_text=schema.data.decode(),
                    )
                writer.write(cids[r.channel_id], r.data, r.log_time, r.publish_time)
    finally:
        writer.close()
    if in_place:
        folder.mkdir(exist_ok=True)
        if src.parent == folder:  # keep the damaged file beside the repaired one
            os.replace(src, src.with_name(src.name + ".damaged"))
        for produced in (target / name, target / "metadata.yaml"):
            os.replace(produced, folder / produced.name)
        target.rmdir()
    return report, folder
