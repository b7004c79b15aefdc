"""The architecture as the code has it: core never imports the app or viser; no import cycles."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("core", "app", "scenes")


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> set[str]:
    """Every module named by an import in ``path``, lazy ones inside functions included."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return names


def import_graph() -> dict[str, set[str]]:
    files = [path for package in PACKAGES for path in (ROOT / package).rglob("*.py")]
    modules = {module_name(path): path for path in files}
    return {name: imports(path) & set(modules) - {name} for name, path in modules.items()}


# The command line is the one door from core to the app: `serve` and `bench --lab` import it
# lazily, so `letitroll run` never loads viser.
APP_DOOR = ROOT / "core" / "cli.py"


def test_core_knows_nothing_of_the_app_or_viser() -> None:
    files = (ROOT / "core").rglob("*.py")
    for path in files:
        if path == APP_DOOR:
            top_level = {
                n.module for n in ast.parse(path.read_text()).body if isinstance(n, ast.ImportFrom)
            }
            assert not any(str(m).startswith(("app", "viser")) for m in top_level)
            continue
        for name in imports(path):
            assert not name.startswith(("app", "viser")), f"{path.name} imports {name}"


def test_no_module_imports_itself_through_others() -> None:
    graph = import_graph()
    done: set[str] = set()

    def visit(node: str, path: list[str]) -> None:
        if node in path:
            raise AssertionError("import cycle: " + " -> ".join([*path[path.index(node) :], node]))
        if node in done:
            return
        for target in sorted(graph[node]):
            visit(target, [*path, node])
        done.add(node)

    for module in sorted(graph):
        visit(module, [])
