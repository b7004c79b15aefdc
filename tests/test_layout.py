"""The architecture as the code has it: each folder is one layer, a layer imports only the
layers below it, and no module imports itself through others.

Every import statement is read: at the top, inside functions (lazy ones), and under
``if TYPE_CHECKING:`` (a type checker follows those too), with no exceptions. Relative imports
are read as the absolute names they stand for. The package is every folder under the root
that has an ``__init__.py`` (the root's own ``__init__`` and ``__main__`` included), found,
not listed.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "letitroll"

# The layers, lowest first: (name, module prefixes, the layers it may import). A module
# belongs to the layer of its longest matching prefix.
LAYERS: list[tuple[str, tuple[str, ...], tuple[str, ...]]] = [
    # Pure parts: configs, fields, errors, files, measures, the snapshot document, the rules'
    # Python side, the worlds, the film. They never load the compiled loop.
    ("basics", ("letitroll.core", "letitroll.scenes", "letitroll.core.video"), ()),
    # The compiled loop and its Python side.
    ("loop", ("letitroll.core.loop",), ("basics",)),
    # The public Session, the batch, the copies viewers read, a session saved and made again.
    (
        "session",
        (
            "letitroll.core.session",
            "letitroll.core.session.session",
            "letitroll.core.session.batch",
            "letitroll.core.session.readout",
            "letitroll.core.session.session_snapshot",
            "letitroll.core.session.session_parts",
        ),
        ("basics", "loop"),
    ),
    # Headless experiments, reproduce, sweep, the bench's measures.
    (
        "experiments",
        ("letitroll.experiments", "letitroll.experiments"),
        ("basics", "loop", "session"),
    ),
    # The lab in the browser (viser); its Experiments tab drives experiments/live_claim.py.
    ("lab", ("letitroll.app",), ("basics", "loop", "session", "experiments")),
    # What measures the lab from outside, as a browser does.
    (
        "lab tools",
        (
            "letitroll.lab_tools",
            "letitroll.lab_tools.soak",
            "letitroll.lab_tools.traffic",
            "letitroll.lab_tools.viewer_client",
            "letitroll.lab_tools.lab_benchmark",
            "letitroll.lab_tools.screenshot",
        ),
        ("basics", "loop", "session", "experiments", "lab"),
    ),
    # The command line and the package's own public names, above everything.
    (
        "command line",
        ("letitroll.cli", "letitroll.__main__"),
        ("basics", "loop", "session", "experiments", "lab", "lab tools", "top"),
    ),
    ("top", ("letitroll",), ("basics", "loop", "session", "experiments", "lab", "lab tools")),
]
# Third-party packages only some layers may import.
THIRD_PARTY = {"viser": ("lab", "lab tools"), "playwright": ("lab tools",)}


def package_files() -> list[Path]:
    """Every module of the package: the root's own and those in folders whose every level up
    to the root has an __init__.py (tests/ and tools/ are not the package)."""
    files = [ROOT / "__init__.py", ROOT / "__main__.py"]
    for init in sorted(ROOT.rglob("__init__.py")):
        folder = init.parent
        relative = folder.relative_to(ROOT)
        if not relative.parts or relative.parts[0] in ("tests", "tools", "build", ".venv"):
            continue
        if all((ROOT.joinpath(*relative.parts[:i]) / "__init__.py").exists() for i in
               range(1, len(relative.parts) + 1)):  # fmt: skip
            files += sorted(folder.glob("*.py"))
    return files


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join([PACKAGE, *(parts[:-1] if parts[-1] == "__init__" else parts)])


def absolute(module: str, is_package: bool, level: int, target: str | None) -> str:
    """The absolute module a ``from`` of ``level`` dots in ``module`` names."""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (level - 1)] if level > 1 else base
    return ".".join(base + ([target] if target else []))


def imports(path: Path) -> set[str]:
    """Every module (and ``module.name``) an import statement in ``path`` names: all of them,
    top-level, lazy and TYPE_CHECKING alike, relative ones made absolute."""
    module, is_package = module_name(path), path.name == "__init__.py"
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            source = (
                absolute(module, is_package, node.level, node.module) if node.level else node.module
            )
            assert source, f"{path}: an import with no module"
            names.add(source)
            names.update(f"{source}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return names


def layer_of(module: str) -> str:
    best = max(
        ((prefix, name) for name, prefixes, _ in LAYERS for prefix in prefixes
         if module == prefix or module.startswith(prefix + ".")),
        key=lambda match: len(match[0]),
    )  # fmt: skip
    return best[1]


def import_graph() -> dict[str, set[str]]:
    modules = {module_name(path): path for path in package_files()}
    return {name: imports(path) & set(modules) - {name} for name, path in modules.items()}


def test_the_package_is_every_folder_with_an_init() -> None:
    names = {module_name(path) for path in package_files()}
    for expected in ("letitroll", "letitroll.cli.main", "letitroll.core.config", "letitroll.app"):
        assert expected in names


def test_every_module_imports_the_packages_by_their_installed_names() -> None:
    """No ``import core`` or ``from app ...``: those names are not installed."""
    bare = {path.relative_to(ROOT).parts[0] for path in package_files()} - {
        "__init__.py",
        "__main__.py",
    }
    for path in package_files():
        for name in imports(path):
            assert name.split(".")[0] not in bare, f"{path.relative_to(ROOT)} imports {name}"


def test_the_package_imports_itself_in_one_way() -> None:
    """Relative imports inside the package (as the re-layout writes them, so that tools
    resolve them from the files alone) or absolute ones, never both in one tree."""
    kinds: dict[str, set[str]] = {"relative": set(), "absolute": set()}
    for path in package_files():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                kinds["relative"].add(str(path.relative_to(ROOT)))
            elif isinstance(node, ast.ImportFrom | ast.Import):
                modules = [node.module] if isinstance(node, ast.ImportFrom) else [
                    alias.name for alias in node.names]  # fmt: skip
                if any(m and m.split(".")[0] == PACKAGE for m in modules):
                    kinds["absolute"].add(str(path.relative_to(ROOT)))
    assert not (kinds["relative"] and kinds["absolute"]), (
        f"absolute imports of letitroll in {sorted(kinds['absolute'])[:5]} while others are "
        "relative: write them relative (from ..core.config import ...)"
    )


def test_each_layer_imports_only_the_layers_below_it() -> None:
    allowed = {name: {name, *below} for name, _, below in LAYERS}
    graph = import_graph()
    for module, targets in graph.items():
        mine = layer_of(module)
        for target in targets:
            assert layer_of(target) in allowed[mine], (
                f"{module} ({mine}) imports {target} ({layer_of(target)})"
            )


def test_viser_and_playwright_only_where_the_layers_allow() -> None:
    for path in package_files():
        mine = layer_of(module_name(path))
        for name in imports(path):
            top = name.split(".")[0]
            if top in THIRD_PARTY:
                assert mine in THIRD_PARTY[top], f"{path.relative_to(ROOT)} ({mine}) imports {name}"


def test_the_command_line_loads_the_lab_only_inside_the_commands_that_serve_it() -> None:
    """``letitroll run`` never imports viser: the lab is imported lazily, in functions."""
    for path in package_files():
        if layer_of(module_name(path)) != "command line":
            continue
        module, is_package = module_name(path), path.name == "__init__.py"
        top_level = {
            absolute(module, is_package, node.level, node.module) if node.level else node.module
            for node in ast.parse(path.read_text()).body
            if isinstance(node, ast.ImportFrom)
        }
        for name in top_level:
            assert name, path
            if name.split(".")[0] == PACKAGE:
                assert layer_of(name) not in ("lab", "lab tools"), f"{path.name} imports {name}"
            assert name.split(".")[0] != "viser", f"{path.name} imports {name} at the top"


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
