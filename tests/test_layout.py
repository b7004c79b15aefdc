"""The architecture as the code has it: the command line sits above the lab and the core, the
core never imports the lab or viser, and no module imports itself through others."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Each folder of the repository and the package it installs as.
PACKAGES = {"cli": "letitroll.cli", "core": "letitroll.core", "app": "letitroll.app",
            "scenes": "letitroll.scenes"}  # fmt: skip


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(["letitroll", *(parts[:-1] if parts[-1] == "__init__" else parts)])


def type_checking_only(tree: ast.AST) -> set[ast.AST]:
    """The import nodes under ``if TYPE_CHECKING:``: read by type checkers, never run."""
    guarded: set[ast.AST] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            guarded.update(n for child in node.body for n in ast.walk(child))
    return guarded


def imports(path: Path) -> set[str]:
    """Every module an import in ``path`` runs, lazy ones inside functions included (those
    only a type checker reads, under ``if TYPE_CHECKING:``, left out)."""
    names: set[str] = set()
    tree = ast.parse(path.read_text())
    guarded = type_checking_only(tree)
    for node in ast.walk(tree):
        if node in guarded:
            continue
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return names


def python_files(folder: str) -> list[Path]:
    return sorted((ROOT / folder).rglob("*.py"))


def import_graph() -> dict[str, set[str]]:
    files = [path for folder in PACKAGES for path in python_files(folder)]
    modules = {module_name(path): path for path in files}
    return {name: imports(path) & set(modules) - {name} for name, path in modules.items()}


def test_every_module_imports_the_packages_by_their_installed_names() -> None:
    """No ``import core`` or ``from app ...``: those names are not installed."""
    bare = tuple(PACKAGES)
    for folder in PACKAGES:
        for path in python_files(folder):
            for name in imports(path):
                top = name.split(".")[0]
                assert top not in bare, f"{path.relative_to(ROOT)} imports {name}"


def test_the_core_knows_nothing_of_the_command_line_the_lab_or_viser() -> None:
    for path in python_files("core"):
        for name in imports(path):
            assert not name.startswith(("letitroll.app", "letitroll.cli", "viser")), (
                f"{path.relative_to(ROOT)} imports {name}"
            )


def test_the_lab_knows_nothing_of_the_command_line() -> None:
    for path in python_files("app"):
        for name in imports(path):
            assert not name.startswith("letitroll.cli"), f"{path.relative_to(ROOT)} imports {name}"


def test_the_command_line_loads_the_lab_only_inside_the_commands_that_serve_it() -> None:
    """``letitroll run`` never imports viser: the lab is imported lazily, in functions."""
    for path in python_files("cli"):
        top_level = {
            node.module
            for node in ast.parse(path.read_text()).body
            if isinstance(node, ast.ImportFrom) and node.module
        }
        assert not any(m.startswith(("letitroll.app", "viser")) for m in top_level), path.name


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


def test_the_public_names_are_the_ones_letitroll_says_it_has() -> None:
    """``from letitroll import X`` works for every X in ``__all__``, and for nothing else."""
    import letitroll

    assert sorted(letitroll.__all__) == sorted(letitroll._HOMES)
    for name in letitroll.__all__:
        assert getattr(letitroll, name) is not None, name
