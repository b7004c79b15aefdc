"""The suite stops in one line when the strict editable install lacks a module of the
checkout (one added since the install), instead of a bare ModuleNotFoundError later."""

from __future__ import annotations

from pathlib import Path

from tests.conftest import ROOT, missing_from_install


def test_a_module_added_since_the_install_is_named(tmp_path: Path) -> None:
    checkout, installed = tmp_path / "checkout", tmp_path / "links"
    for tree in (checkout, installed):
        (tree / "core").mkdir(parents=True)
        (tree / "__init__.py").write_text("")
        (tree / "core" / "__init__.py").write_text("")
    (checkout / "core" / "new_module.py").write_text("")
    (checkout / "tests").mkdir()
    (checkout / "tests" / "test_x.py").write_text("")  # tests are not the package's
    (checkout / "setup.py").write_text("")
    assert missing_from_install(checkout, installed) == ["core/new_module.py"]
    (installed / "core" / "new_module.py").symlink_to(checkout / "core" / "new_module.py")
    assert missing_from_install(checkout, installed) == []


def test_the_package_in_use_is_this_checkout_s_whole() -> None:
    import letitroll

    installed = Path(letitroll.__file__).parent
    assert (installed / "__init__.py").resolve() == ROOT / "__init__.py"
    assert missing_from_install(ROOT, installed) == []
