"""The packages depend one way only: scripts -> rl -> tasks (read from the real files)."""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def imported_packages(path):
    """The top-level package of every module `path` imports, at any depth of the file."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
    return found


@pytest.mark.parametrize("package, forbidden", [("tasks", {"rl", "scripts"}),
                                                ("rl", {"scripts"})])
def test_package_does_not_import_the_layers_above(package, forbidden):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"no modules found under {package}/"
    wrong = {str(path.relative_to(ROOT)): sorted(imported_packages(path) & forbidden)
             for path in files}
    assert {path: names for path, names in wrong.items() if names} == {}


def test_the_check_sees_imports():
    assert {"tasks", "numpy"} <= imported_packages(ROOT / "rl" / "planning.py")
