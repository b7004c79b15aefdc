"""`letitroll serve` as a user starts it: port choice, Ctrl-C, a bad port."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Callable

import pytest

from tests.conftest import ROOT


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
        assert all(line.startswith("letitroll serve: ") for line in lines), lines  # no banner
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


def test_serve_checks_its_scene_before_any_server_starts(
    letitroll: Callable[..., subprocess.CompletedProcess[str]],
) -> None:
    result = letitroll("serve", "--scene", "missing.xml", timeout=60)
    assert result.returncode == 2
    assert result.stdout == ""  # no address of a server that was never going to run
    assert result.stderr.strip() == (
        "letitroll serve: --scene missing.xml: scene file not found: missing.xml"
    )


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_serve_passes_the_serve_options_given_on_its_command_line() -> None:
    def serve_line(*assignments: str, env: dict[str, str] | None = None) -> str:
        result = subprocess.run(
            ["make", "-n", "serve", *assignments], cwd=ROOT, capture_output=True, text=True,
            env=env, check=True,
        )  # fmt: skip
        return next(line for line in result.stdout.splitlines() if "letitroll serve" in line)

    line = serve_line("PORT=8123", "SCENE=basin", "SNAPSHOT=a b.json", "MAX_SNAPSHOT_MB=4")
    assert line.split("letitroll serve", 1)[1].split() == [
        "--port", "'8123'", "--scene", "'basin'", "--snapshot", "'a", "b.json'",
        "--max-snapshot-mb", "'4'",
    ]  # fmt: skip
    from_environment = serve_line(env={**os.environ, "PORT": "9", "HOST": "example"})
    assert from_environment.split("letitroll serve", 1)[1].split() == []
