"""Fixtures the test modules share: ports and waiting, the CLI, small scenes, the lab, a browser.

Every fixture that writes puts its files under pytest's temporary folders, never in the working
directory. Browser tests skip when chromium or playwright is missing, except in CI (``CI`` set
to anything but ``false``/``0``), where a missing browser is a failure.
"""

from __future__ import annotations

import inspect
import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import pytest

from letitroll.core.config import SessionConfig

if TYPE_CHECKING:  # the lab's fixtures import the app when a lab test asks for them, so the
    # core's tests run without viser
    from playwright.sync_api import Browser, Page

    from letitroll.app.server import Lab

ROOT = Path(__file__).resolve().parent.parent  # the checkout under test


def missing_from_install(root: Path, installed: Path) -> list[str]:
    """The package's modules under ``root`` that the installed package ``installed`` lacks.

    The editable install is strict (a tree of links, one per file, that pyright and editors
    read): a module added since the install has no link, and importing it fails with a bare
    ModuleNotFoundError. Empty when the package is imported from the checkout itself."""
    if installed.resolve() == root:
        return []
    skipped = {"tests", "tools", "build", ".venv", ".git"}
    return sorted(
        str(path.relative_to(root))
        for path in root.rglob("*.py")
        if not skipped & set(path.relative_to(root).parts)
        and path.name != "setup.py"
        and not (installed / path.relative_to(root)).exists()
    )


def pytest_configure(config: pytest.Config) -> None:
    """Stops at once, in one line, when the install predates a module of the checkout."""
    import letitroll

    installed = Path(letitroll.__file__).parent
    if (installed / "__init__.py").resolve() != ROOT / "__init__.py":
        pytest.exit(
            f"letitroll is installed from {installed.resolve()}, not from {ROOT}: "
            "run `make test-fast` here, which installs this checkout",
            returncode=4,
        )
    missing = missing_from_install(ROOT, installed)
    if missing:
        pytest.exit(f"the editable install has no link to {', '.join(missing[:3])}"
                    f"{' ...' if len(missing) > 3 else ''} (added since it was made): run "
                    "`make test-fast` (or any make target), which installs it again",
                    returncode=4)  # fmt: skip


# The slow marker, derived from what a test uses (not applied by hand).
# A test is slow when it starts whole processes or a browser: a fixture that does (below) or
# a call of subprocess in its own code. `make test-fast` leaves slow tests out.
SLOW_FIXTURES = frozenset({"browser", "open_lab", "page", "letitroll", "serve", "wait_for_server"})


def starts_a_process(function: Any) -> bool:
    """Whether a test function's own code starts a process (subprocess, sys.executable)."""
    try:
        source = inspect.getsource(function)
    except (OSError, TypeError):
        return False
    return "subprocess." in source or "sys.executable" in source


def pytest_addoption(parser: pytest.Parser) -> None:
    """``--reverse``: run the tests in reverse order, to show that none needs another first."""
    parser.addoption("--reverse", action="store_true", help="run the tests in reverse order")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark slow every test that uses a slow fixture or starts a process itself; with
    ``--reverse``, reverse the order the tests run in."""
    if config.getoption("reverse"):
        items.reverse()
    for item in items:
        uses = set(getattr(item, "fixturenames", ()))
        function = getattr(item, "function", None)
        if uses & SLOW_FIXTURES or (function is not None and starts_a_process(function)):
            item.add_marker(pytest.mark.slow)


# Scenes as inline MJCF, written to a temporary file by the fixtures below (robots are added in
# code, so a scene is terrain only).
ALL_GEOMS_XML = """
<mujoco>
  <asset>
    <hfield name="bowl" nrow="5" ncol="7" size="4 3 2 0.5" elevation="
      0.00 0.03 0.06 0.09 0.12 0.15 0.18
      0.21 0.24 0.26 0.29 0.32 0.35 0.38
      0.41 0.44 0.47 0.50 0.53 0.56 0.59
      0.62 0.65 0.68 0.71 0.74 0.76 0.79
      0.82 0.85 0.88 0.91 0.94 0.97 1.00"/>
    <mesh name="tetra" vertex="0 0 0  1 0 0  0 1 0  0 0 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="10 8 0.1"/>
    <geom name="block" type="box" pos="3 0 0.5" size="0.5 0.25 0.5" rgba="1 0 0 1"/>
    <geom name="ball" type="sphere" pos="-3 0 1" size="0.4"/>
    <geom name="pill" type="capsule" pos="0 3 1" size="0.2 0.5"/>
    <geom name="can" type="cylinder" pos="0 -3 1" size="0.3 0.4"/>
    <geom name="egg" type="ellipsoid" pos="5 5 1" size="0.3 0.2 0.1"/>
    <geom name="tetra" type="mesh" mesh="tetra" pos="-5 -5 0"/>
    <geom name="bowl" type="hfield" hfield="bowl" pos="0 0 -1"/>
    <geom name="hidden" type="box" size="1 1 1" group="4"/>
    <body name="loose" pos="8 8 1"><freejoint/><geom type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>
"""

PLANE_XML = "<mujoco><worldbody><geom type='plane' size='10 10 .1'/></worldbody></mujoco>"

WALL_XML = """
<mujoco>
  <worldbody>
    <geom type="plane" size="30 30 0.1"/>
    <geom type="box" pos="4 0 0" size="0.3 5 1"/>
  </worldbody>
</mujoco>
"""

RAMP_XML = """
<mujoco>
  <worldbody>
    <geom type="plane" size="20 20 0.1"/>
    <geom type="box" pos="0 5 0" euler="10 0 0" size="5 3 0.2"/>
  </worldbody>
</mujoco>
"""

BROKEN_XML = "<mujoco><worldbody><geom type='plane'"  # cut off: not valid MJCF

# Every wait below waits for an event; its limit is only how long to wait before calling the
# event lost. Limits are what a test needs on a quiet machine times PATIENCE, so that a machine
# five times slower or as busy (CI runners, a load average of 15 on two cores) still passes,
# and a quiet one waits no longer than the event takes.
PATIENCE = 5.0
PAGE_TIMEOUT_MS = 150_000  # Playwright's limit for every action and wait on a page


# Ports and waiting.


@pytest.fixture(scope="session")
def free_port() -> Callable[[], int]:
    """A function giving a TCP port on 127.0.0.1 that is free at the moment of asking."""
    from letitroll.lab_tools.ports import free_port

    return free_port


@pytest.fixture(scope="session")
def wait_for() -> Callable[..., None]:
    """A function polling ``condition`` until true; the test fails naming ``what`` on timeout."""

    def wait_for(
        condition: Callable[[], Any], timeout: float = 10.0, what: str | Callable[[], str] = ""
    ) -> None:
        timeout *= PATIENCE  # a limit, not a pause: see PATIENCE
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return
            time.sleep(0.02)
        said = what() if callable(what) else what  # a callable says what it saw at the end
        pytest.fail(f"timed out after {timeout} s waiting for {said or condition}")

    return wait_for


@pytest.fixture(scope="session")
def wait_for_server() -> Callable[..., bytes]:
    """A function fetching ``url`` until the server answers; returns the body of the answer."""

    def wait_for_server(url: str, timeout: float = 30.0) -> bytes:
        timeout *= PATIENCE
        deadline = time.monotonic() + timeout
        while True:
            try:
                with urllib.request.urlopen(url, timeout=5) as answer:
                    return answer.read()
            except OSError as error:
                if time.monotonic() > deadline:
                    pytest.fail(f"{url} did not answer within {timeout} s: {error}")
                time.sleep(0.1)

    return wait_for_server


# The command line.


@pytest.fixture
def letitroll(tmp_path: Path) -> Callable[..., subprocess.CompletedProcess[str]]:
    """A function running ``python -m letitroll.cli ARGS`` in ``tmp_path`` (or ``cwd``) to
    the end."""

    def letitroll(
        *args: str, cwd: Path | None = None, timeout: float = 300
    ) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "letitroll.cli", *args],
            capture_output=True,
            text=True,
            cwd=cwd or tmp_path,
            timeout=timeout,
        )

    return letitroll


@pytest.fixture
def serve(tmp_path: Path) -> Iterator[Callable[..., subprocess.Popen[str]]]:
    """A function starting ``letitroll serve ARGS`` in ``tmp_path``; stopped after the test."""
    processes: list[subprocess.Popen[str]] = []

    def serve(*args: str) -> subprocess.Popen[str]:
        process = subprocess.Popen(
            [sys.executable, "-m", "letitroll.cli", "serve", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=tmp_path,
        )
        processes.append(process)
        return process

    yield serve
    for process in processes:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.communicate(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.communicate()


# Scenes.


@pytest.fixture
def write_scene(tmp_path: Path) -> Callable[..., Path]:
    """A function writing MJCF ``text`` (and a sidecar, if given) to ``tmp_path/NAME.xml``."""

    def write_scene(text: str, name: str = "scene", sidecar: dict | str | None = None) -> Path:
        path = tmp_path / f"{name}.xml"
        path.write_text(text)
        if sidecar is not None:
            sidecar_text = sidecar if isinstance(sidecar, str) else json.dumps(sidecar)
            path.with_suffix(".json").write_text(sidecar_text)
        return path

    return write_scene


@pytest.fixture
def all_geoms_scene(write_scene: Callable[..., Path]) -> Path:
    """A scene with one geom of every kind MuJoCo has, a moving body and a hidden group."""
    return write_scene(ALL_GEOMS_XML, "all_geoms")


@pytest.fixture
def plane_scene(write_scene: Callable[..., Path]) -> Path:
    """A plain floor, 20 by 20."""
    return write_scene(PLANE_XML, "plane_only")


@pytest.fixture
def wall_scene(write_scene: Callable[..., Path]) -> Path:
    """A large floor with one wall beside the start."""
    return write_scene(WALL_XML, "wall")


@pytest.fixture
def ramp_scene(write_scene: Callable[..., Path]) -> Path:
    """A floor with a tilted box, and a sidecar putting the sphere at (3, -2)."""
    return write_scene(RAMP_XML, "ramp", sidecar={"starts": [[3.0, -2.0]]})


@pytest.fixture
def broken_scene(write_scene: Callable[..., Path]) -> Path:
    """A scene file cut off in the middle of a tag."""
    return write_scene(BROKEN_XML, "broken")


# The lab and a browser to look at it.


@pytest.fixture
def start_lab(
    tmp_path_factory: pytest.TempPathFactory,
    free_port: Callable[[], int],
    wait_for_server: Callable[..., bytes],
) -> Iterator[Callable[[SessionConfig], Lab]]:
    """A function starting a lab in this process once it answers; stopped after the test.

    Every test gets labs of its own (one starts in well under a second), so no test sees what
    another one did to a lab, and each passes alone or in any order."""
    labs: list[Lab] = []

    def start_lab(config: SessionConfig) -> Lab:
        folder = tmp_path_factory.mktemp("snapshots")
        from letitroll.app.server import Lab

        lab = Lab(config, port=free_port(), studio_lighting=False, snapshots=folder)
        labs.append(lab.start())
        wait_for_server(f"http://127.0.0.1:{lab.port}")
        return lab

    yield start_lab
    for lab in labs:
        lab.stop()


def in_ci() -> bool:
    """Whether we run in CI, where browser tests must run."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def browser_missing(reason: str) -> NoReturn:
    """Skip for ``reason``; in CI fail instead, since there the browser tests must run."""
    if in_ci():
        pytest.fail(f"CI needs the browser tests, but {reason}", pytrace=False)
    pytest.skip(reason)


@pytest.fixture(scope="session")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Browser]:
    """Debian's headless chromium driven by playwright, shared by every browser test."""
    from letitroll.lab_tools import screenshot  # where chromium is and how the lab starts it

    if not os.path.exists(screenshot.CHROMIUM):
        browser_missing(
            f"chromium is not installed ({screenshot.CHROMIUM}; apt-get install chromium)"
        )
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        browser_missing("playwright is not installed (pip install -e '.[test]')")
    home = tmp_path_factory.mktemp("chromium")
    # chromium's dconf and caches land here rather than in ~/.cache and ~/.config.
    runtime = home / "runtime"
    runtime.mkdir(mode=0o700)
    env = {
        **os.environ,
        "XDG_CACHE_HOME": str(home / "cache"),
        "XDG_CONFIG_HOME": str(home / "config"),
        "XDG_RUNTIME_DIR": str(runtime),
    }
    with sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=screenshot.CHROMIUM, args=screenshot.CHROMIUM_ARGS, env=env
        )
        yield browser
        browser.close()


@pytest.fixture
def open_lab(browser: Browser) -> Iterator[Callable[[Lab], Page]]:
    """A function opening a new 1200x800 page on ``lab``, once its controls are there. The
    pages live in this test's own browser context (no storage, cookies or pages shared with
    another test), closed after it; every wait on a page has a limit of PAGE_TIMEOUT_MS
    (explicit limits are multiplied too)."""
    context = browser.new_context(viewport={"width": 1200, "height": 800})
    context.set_default_timeout(PAGE_TIMEOUT_MS)
    context.set_default_navigation_timeout(PAGE_TIMEOUT_MS)

    def open_lab(lab: Lab) -> Page:
        page = context.new_page()
        page.goto(f"http://127.0.0.1:{lab.port}")
        page.get_by_text("Reset (this seed)").wait_for()
        return page

    yield open_lab
    context.close()


@pytest.fixture
def page(open_lab: Callable[[Lab], Page], lab: Lab) -> Iterator[Page]:
    """A fresh page on the test's own ``lab`` (a module's ``lab`` fixture), closed before
    the lab stops."""
    page = open_lab(lab)
    yield page
    page.close()


@pytest.fixture(scope="session")
def show_tab() -> Callable[[Page, str], None]:
    """A function clicking the tab called ``name`` on ``page``."""

    def show_tab(page: Page, name: str) -> None:
        page.get_by_role("tab", name=name).first.click()

    return show_tab
