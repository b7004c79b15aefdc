"""A free TCP port on 127.0.0.1, for the lab tools and the tests that start a lab or a server."""

from __future__ import annotations

import socket


def free_port() -> int:
    """A port on 127.0.0.1 that is free at the moment of asking."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]
