"""`letitroll serve` as a user starts it: port choice, Ctrl-C, a bad port."""

from __future__ import annotations

import signal
import socket
import subprocess
import time
from collections.abc import Callable


def test_serve_moves_off_a_taken_port_and_stops_on_ctrl_c(
    serve: Callable[..., subprocess.Popen[str]], wait_for_server: Callable[..., bytes]
) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        process = serve("--port", str(port))
        assert process.stdout is not None
        lines = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not any("the lab is at" in s for s in lines):
            lines.append(process.stdout.readline())
        text = "".join(lines)
        assert f"port {port} is in use" in text
        assert "the lab is at http://127.0.0.1:" in text
        served = int(text.split("the lab is at http://127.0.0.1:")[1].split(";")[0])
        assert served != port
        assert b"<html" in wait_for_server(f"http://127.0.0.1:{served}", timeout=10).lower()
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=20)
    assert process.returncode == 0
    assert "stopped" in stderr and "Traceback" not in stderr


def test_serve_rejects_a_bad_port_in_one_line(
    letitroll: Callable[..., subprocess.CompletedProcess[str]],
) -> None:
    result = letitroll("serve", "--port", "70000", timeout=60)
    assert result.returncode == 2
    assert result.stderr.strip() == "letitroll serve: --port 70000: must be between 1 and 65535"


def test_serving_beyond_loopback_warns_that_anyone_can_control_it():
    from letitroll.app.server import exposure_warning

    assert exposure_warning("127.0.0.1", 8 << 20) is None
    assert exposure_warning("localhost", 8 << 20) is None
    warning = exposure_warning("0.0.0.0", 8 << 20)
    assert warning is not None and "anyone" in warning and "8 MB" in warning
