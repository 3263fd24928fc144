"""ROS topics as Foxglove channels: the library half of the foxglove_bridge node (no rclpy).

Each ROS topic becomes one channel of a Foxglove SDK context, with message encoding ``cdr`` and
a ``ros2msg`` schema built by fish_bringup.mcap_schema (the same text the recorder writes into
MCAP files, which is what Foxglove decodes), so the bridge forwards the CDR bytes it receives
unchanged, as ROS's foxglove_bridge does. ``sync()`` is given the graph's current topics and
opens channels for new ones and closes those whose publishers are gone; which channels have
subscribed clients is tracked from the server listener's callbacks (an SDK thread) so the node
subscribes to a ROS topic only while a client wants it.
"""

from __future__ import annotations

import fnmatch
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import foxglove
from foxglove.websocket import ChannelView, Client

from fish_bringup.mcap_schema import SchemaError, ros2msg_schema, schema_name


@dataclass
class TopicChannel:
    """One bridged topic: its ROS type and its Foxglove channel."""

    topic: str
    type_name: str
    channel: foxglove.Channel

    @property
    def id(self) -> int:
        return self.channel.id()


def topic_wanted(topic: str, include: Iterable[str] = (), exclude: Iterable[str] = ()) -> bool:
    """Every topic (or those matching include), except hidden ones and those matching exclude."""
    if any(fnmatch.fnmatchcase(topic, p) for p in exclude):
        return False
    include = list(include)
    if include:
        return any(fnmatch.fnmatchcase(topic, p) for p in include)
    return not any(part.startswith("_") for part in topic.split("/"))


class ChannelSet:
    """The channels of one Foxglove context, one per ROS topic, and which of them clients want."""

    def __init__(self, context: foxglove.Context, schema: Callable[[str], str] = ros2msg_schema):
        self.context = context
        self.schema = schema
        self.channels: dict[str, TopicChannel] = {}
        self.refused: dict[str, str] = {}  # topic -> why it is not bridged (reported once)
        self._by_id: dict[int, TopicChannel] = {}
        self._lock = threading.Lock()
        self._subscribers: dict[int, set[int]] = {}  # channel id -> client ids

    def sync(self, topics: dict[str, str]) -> tuple[list[str], list[str]]:
        """Make the channels those of ``topics`` (topic -> type); returns (opened, closed) topics."""
        opened, closed = [], []
        for topic in [t for t, c in self.channels.items() if topics.get(t) != c.type_name]:
            self.close(topic)
            closed.append(topic)
        for topic, type_name in topics.items():
            if topic in self.channels or topic in self.refused:
                continue
            try:
                text = self.schema(type_name)
            except SchemaError as err:
                self.refused[topic] = str(err)
                continue
            schema = foxglove.Schema(name=schema_name(type_name), encoding="ros2msg", data=text.encode())
            channel = foxglove.Channel(
                topic, schema=schema, message_encoding="cdr", context=self.context, metadata={"ros_type": type_name}
            )
            entry = TopicChannel(topic, type_name, channel)
            self.channels[topic] = entry
            self._by_id[entry.id] = entry
            opened.append(topic)
        return opened, closed

    def close(self, topic: str) -> None:
        entry = self.channels.pop(topic, None)
        if entry is not None:
            self._by_id.pop(entry.id, None)
            with self._lock:
                self._subscribers.pop(entry.id, None)
            entry.channel.close()

    def close_all(self) -> None:
        for topic in list(self.channels):
            self.close(topic)

    # --- which channels clients want (called from the server's thread) --------------------
    def subscribed(self, client_id: int, channel_id: int) -> None:
        with self._lock:
            self._subscribers.setdefault(channel_id, set()).add(client_id)

    def unsubscribed(self, client_id: int, channel_id: int) -> None:
        with self._lock:
            clients = self._subscribers.get(channel_id)
            if clients is not None:
                clients.discard(client_id)
                if not clients:
                    del self._subscribers[channel_id]

    def wanted_topics(self) -> set[str]:
        """Topics that at least one client subscribes to now."""
        with self._lock:
            ids = [cid for cid, clients in self._subscribers.items() if clients]
        return {self._by_id[cid].topic for cid in ids if cid in self._by_id}

    def log(self, topic: str, data: bytes, log_time_ns: int) -> bool:
        """Forward one message's CDR bytes; False when the topic has no channel (any more)."""
        entry = self.channels.get(topic)
        if entry is None:
            return False
        entry.channel.log(bytes(data), log_time=int(log_time_ns))
        return True


class Listener(foxglove.ServerListener):
    """The server listener that keeps a ChannelSet's subscriptions (and wakes the node up)."""

    def __init__(self, channels: ChannelSet, changed: Callable[[], None] = lambda: None):
        self.channels = channels
        self.changed = changed

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        self.channels.subscribed(client.id, channel.id)
        self.changed()

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        self.channels.unsubscribed(client.id, channel.id)
        self.changed()
