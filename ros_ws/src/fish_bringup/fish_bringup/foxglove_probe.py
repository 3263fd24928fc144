"""A minimal Foxglove WebSocket client: what the bridge advertises and sends, for tests and benchmarks.

Speaks the published Foxglove WebSocket protocol (subprotocol ``foxglove.sdk.v1``) over the
``websockets`` package's threaded client: JSON ``serverInfo``/``advertise``/``unadvertise``
from the server, ``subscribe``/``unsubscribe`` to it, and binary message-data frames (opcode 1,
subscription id uint32, log time uint64 ns, payload; little endian) and time frames (opcode 2).
A reader thread collects everything; ``wait()`` polls a condition. Only meant for localhost.
"""

from __future__ import annotations

import json
import struct
import threading
import time
from collections import defaultdict

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA, TIME = 0x01, 0x02


class FoxgloveProbe:
    """Connects to ``url`` (ws://127.0.0.1:PORT) and records what arrives."""

    def __init__(self, url: str, timeout: float = 5.0):
        from websockets.sync.client import connect

        self.ws = connect(url, subprotocols=[SUBPROTOCOL], open_timeout=timeout, max_size=None)
        self.lock = threading.Lock()
        self.server_info: dict | None = None
        self.channels: dict[int, dict] = {}  # channel id -> advertised channel
        self.messages: dict[str, list[tuple[int, bytes]]] = defaultdict(list)  # topic -> (log time, CDR)
        self.times: list[int] = []
        self._subs: dict[int, str] = {}  # subscription id -> topic
        self._next = 1
        self.error: Exception | None = None
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            for frame in self.ws:
                if isinstance(frame, str):
                    self._on_json(json.loads(frame))
                elif frame and frame[0] == MESSAGE_DATA:
                    sub, log_time = struct.unpack_from("<IQ", frame, 1)
                    with self.lock:
                        topic = self._subs.get(sub)
                        if topic is not None:
                            self.messages[topic].append((log_time, bytes(frame[13:])))
                elif frame and frame[0] == TIME:
                    with self.lock:
                        self.times.append(struct.unpack_from("<Q", frame, 1)[0])
        except ConnectionClosed:
            pass
        except Exception as err:  # kept for the test to see, not swallowed
            self.error = err

    def _on_json(self, msg: dict) -> None:
        with self.lock:
            if msg.get("op") == "serverInfo":
                self.server_info = msg
            elif msg.get("op") == "advertise":
                for ch in msg["channels"]:
                    self.channels[ch["id"]] = ch
            elif msg.get("op") == "unadvertise":
                for cid in msg["channelIds"]:
                    self.channels.pop(cid, None)

    def topics(self) -> dict[str, dict]:
        """Advertised channels by topic."""
        with self.lock:
            return {ch["topic"]: ch for ch in self.channels.values()}

    def subscribe(self, *topics: str) -> None:
        """Subscribe to the advertised channels of topics (KeyError for one not advertised)."""
        chans = self.topics()
        subs = []
        with self.lock:
            for topic in topics:
                sid, self._next = self._next, self._next + 1
                self._subs[sid] = topic
                subs.append({"id": sid, "channelId": chans[topic]["id"]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def unsubscribe(self, *topics: str) -> None:
        with self.lock:
            ids = [sid for sid, t in self._subs.items() if t in topics]
            for sid in ids:
                del self._subs[sid]
        self.ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": ids}))

    def count(self, topic: str) -> int:
        with self.lock:
            return len(self.messages.get(topic, ()))

    def wait(self, condition, timeout: float = 10.0, step: float = 0.02) -> bool:
        """Poll condition() until true or timeout [s]."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if condition():
                return True
            time.sleep(step)
        return bool(condition())

    def close(self) -> None:
        self.ws.close()
        self._reader.join(2.0)

    def abort(self) -> None:
        """Drop the TCP connection without a closing handshake (a client that dies)."""
        self.ws.socket.close()
        self._reader.join(2.0)
