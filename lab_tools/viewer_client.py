"""Browser-like viewers for load and traffic measurements: they speak viser's websocket
protocol as its client does (the version subprotocol, a first camera message) without a
browser, so many of them fit on one machine."""

from __future__ import annotations

import base64
import os
import socket
import threading
import time

import msgspec
import viser
from websockets.sync.client import ClientConnection, connect

CAMERA = {  # viser counts a client as connected from its first camera message
    "type": "ViewerCameraMessage",
    "wxyz": [1.0, 0.0, 0.0, 0.0],
    "position": [12.0, 12.0, 12.0],
    "fov": 1.0,
    "near": 0.01,
    "far": 1000.0,
    "image_height": 900,
    "image_width": 1400,
    "look_at": [0.0, 0.0, 0.0],
    "up_direction": [0.0, 0.0, 1.0],
}


class ReadingClient:
    """A viewer that announces its camera and reads every message, counting them and their
    bytes and keeping the longest wait between two of them (after ``start_gaps``)."""

    def __init__(self, port: int) -> None:
        self.connection: ClientConnection = connect(
            f"ws://127.0.0.1:{port}",
            subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            max_size=None,
            open_timeout=30,
        )
        self.connection.send(msgspec.msgpack.encode(CAMERA))
        self.messages = 0
        self.bytes = 0
        self.error: str | None = None
        self.longest_gap = 0.0  # seconds, since ``start_gaps``
        self._last: float | None = None
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        try:
            for message in self.connection:
                self.messages += 1
                self.bytes += len(message)
                now = time.monotonic()
                if self._last is not None:
                    self.longest_gap = max(self.longest_gap, now - self._last)
                    self._last = now
        except Exception as error:  # the connection dropped: an error unless we closed it
            self.error = f"{type(error).__name__}: {error}"

    def start_gaps(self) -> None:
        """Measure the longest wait between messages from now on (the initial scene, sent in
        one burst after connecting, is left out)."""
        self.longest_gap, self._last = 0.0, time.monotonic()

    def close(self) -> None:
        self.connection.close()
        self._thread.join(timeout=5)


def stalled_client(port: int) -> socket.socket:
    """A viewer that completes the websocket handshake and then never reads a byte."""
    stalled = socket.create_connection(("127.0.0.1", port), timeout=30)
    key = base64.b64encode(os.urandom(16)).decode()
    stalled.sendall(
        (
            f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
            f"Sec-WebSocket-Protocol: viser-v{viser.__version__}\r\n\r\n"
        ).encode()
    )
    stalled.recv(1024)  # the 101 answer; from here on it reads nothing
    return stalled
