"""Write a rosbag2-compatible MCAP bag folder (docs/bag-format.md).

A bag is a folder ``<name>/`` holding ``<name>_0.mcap`` (profile ``ros2``, zstd chunks, chunk and
message indexes, Statistics, a ``rosbag2`` Metadata record) and ``metadata.yaml`` (version 9),
written at close. Each completed chunk is written through to the file at once, so a killed
recorder loses at most the chunk in progress (see fish_bringup.recovery). Times are in ns.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.writer import CompressionType, Writer

from fish_bringup.mcap_schema import ros2msg_schema, schema_name
from fish_bringup.qos import QosSpec, qos_list_to_yaml, qos_to_dict

LIBRARY = "fish_bringup recorder (mcap python)"
METADATA_VERSION = 9
COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}


class BagExists(FileExistsError):
    """Refuse to overwrite a bag."""


class _WriteThrough:
    """A file whose every write reaches the kernel at once (no user-space buffer to lose on kill -9).

    Deliberately not an io.RawIOBase: mcap's Writer would wrap that in a BufferedWriter.
    """

    def __init__(self, path: Path):
        self._f = open(path, "xb", buffering=0)  # noqa: SIM115

    def write(self, b) -> int:
        view = memoryview(b)
        done = 0
        while done < len(view):
            done += self._f.write(view[done:])
        return done

    def tell(self) -> int:
        return self._f.tell()

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self._f.close()


@dataclass
class TopicStats:
    name: str
    type: str
    offered_qos: list[QosSpec]
    type_hash: str
    channel_id: int
    count: int = 0


@dataclass
class BagSummary:
    """What a closed bag holds."""

    folder: Path
    file: Path
    message_count: int
    start_ns: int
    end_ns: int
    topics: dict[str, int] = field(default_factory=dict)


def bag_file_name(folder: Path) -> str:
    return f"{Path(folder).name}_0.mcap"


class BagWriter:
    """Writes messages (CDR bytes) of any number of topics into one bag folder."""

    def __init__(
        self,
        folder: str | os.PathLike,
        compression: str = "zstd",
        chunk_size: int = 1024 * 1024,
        max_chunk_interval: float = 1.0,
        schema_loader=None,
        ros_distro: str | None = None,
        file_name: str | None = None,
    ):
        if compression not in COMPRESSION:
            raise ValueError(f"compression must be one of {sorted(COMPRESSION)}, got {compression!r}")
        self.folder = Path(folder)
        if self.folder.exists() and any(self.folder.iterdir()):
            raise BagExists(f"bag folder {self.folder} exists and is not empty; choose another output")
        self.folder.mkdir(parents=True, exist_ok=True)
        self.file = self.folder / (file_name or bag_file_name(self.folder))
        self._stream = _WriteThrough(self.file)
        self._writer = Writer(self._stream, chunk_size=chunk_size, compression=COMPRESSION[compression])
        self._writer.start(profile="ros2", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicStats] = {}
        self._by_channel: dict[int, TopicStats] = {}
        self._schema_loader = schema_loader
        self.max_chunk_interval = max_chunk_interval
        self._last_flush = time.monotonic()
        self._pending = 0
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.message_count = 0
        self.ros_distro = ros_distro or os.environ.get("ROS_DISTRO", "jazzy")
        self.closed = False

    def add_topic(
        self,
        topic: str,
        type_name: str,
        offered_qos: list[QosSpec],
        type_hash: str = "",
        schema_text: str | None = None,
    ) -> int:
        """Register a topic (``pkg/msg/Type``); returns its channel id. Same topic twice: same id.

        The schema is built from the installed .msg files unless schema_text is given.
        """
        if topic in self.topics:
            return self.topics[topic].channel_id
        name = schema_name(type_name)
        if name not in self._schemas:
            if schema_text is not None:
                text = schema_text
            elif self._schema_loader is None:
                text = ros2msg_schema(name)
            else:
                text = ros2msg_schema(name, self._schema_loader)
            self._schemas[name] = self._writer.register_schema(name, "ros2msg", text.encode())
        metadata = {"offered_qos_profiles": qos_list_to_yaml(offered_qos), "topic_type_hash": type_hash or ""}
        cid = self._writer.register_channel(topic, "cdr", self._schemas[name], metadata)
        stats = TopicStats(topic, name, list(offered_qos), type_hash or "", cid)
        self.topics[topic] = stats
        self._by_channel[cid] = stats
        return cid

    def write(self, channel_id: int, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Append one serialized message; log_time = receive time [ns]."""
        stats = self._by_channel[channel_id]
        log_time_ns = int(log_time_ns)
        self._writer.add_message(
            channel_id,
            log_time=log_time_ns,
            data=bytes(data),
            publish_time=log_time_ns if publish_time_ns is None else int(publish_time_ns),
            sequence=stats.count,
        )
        stats.count += 1
        self.message_count += 1
        self._pending += 1
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = log_time_ns if self.end_ns is None else max(self.end_ns, log_time_ns)
        self.flush_if_due()

    def flush_if_due(self) -> bool:
        """Close the chunk in progress if it is older than max_chunk_interval [s]."""
        if self._pending and time.monotonic() - self._last_flush >= self.max_chunk_interval:
            self.flush()
            return True
        return False

    def flush(self) -> None:
        """Finish the chunk in progress and write it through to the file."""
        self._writer.flush()
        self._pending = 0
        self._last_flush = time.monotonic()

    def metadata(self) -> dict:
        """The ``metadata.yaml`` content (rosbag2_bagfile_information, version 9)."""
        start = self.start_ns or 0
        duration = (self.end_ns - self.start_ns) if self.start_ns is not None else 0
        return bag_metadata(
            self.file.name, list(self.topics.values()), start, duration, self.message_count, self.ros_distro
        )

    def close(self) -> BagSummary:
        """Finalize the MCAP file (summary, indexes, Statistics) and write metadata.yaml."""
        if not self.closed:
            meta = self.metadata()
            self._writer.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(meta, sort_keys=False)})
            self._writer.finish()
            self._stream.close()
            write_metadata_yaml(self.folder, meta)
            self.closed = True
        return BagSummary(
            self.folder,
            self.file,
            self.message_count,
            self.start_ns or 0,
            self.end_ns or 0,
            {t: s.count for t, s in self.topics.items()},
        )

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def bag_metadata(file_name: str, topics: list, start_ns: int, duration_ns: int, count: int, distro: str) -> dict:
    """rosbag2_bagfile_information (version 9) for one storage file."""
    return {
        "rosbag2_bagfile_information": {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": int(duration_ns)},
            "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
            "message_count": int(count),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": [qos_to_dict(q) for q in t.offered_qos],
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": int(t.count),
                }
                for t in topics
            ],
            # MCAP chunk compression is internal to the storage file: rosbag2's file
            # compression stays off, or `ros2 bag play` would try to decompress the file.
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [file_name],
            "files": [
                {
                    "path": file_name,
                    "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
                    "duration": {"nanoseconds": int(duration_ns)},
                    "message_count": int(count),
                }
            ],
            "custom_data": {},
            "ros_distro": distro,
        }
    }


def write_metadata_yaml(folder: Path, meta: dict) -> Path:
    path = Path(folder) / "metadata.yaml"
    tmp = path.with_suffix(".yaml.tmp")
    tmp.write_text(yaml.safe_dump(meta, sort_keys=False, default_flow_style=False))
    os.replace(tmp, path)
    return path
