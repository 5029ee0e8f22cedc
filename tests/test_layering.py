"""The packages depend one way only: scripts -> rl -> tasks, and inside `rl` nothing
outside `rl/experiments/` imports `rl.experiments` (the runners take the experiment
they run as a value). Read from the real files."""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def imported_modules(path, root=ROOT):
    """The dotted name of every module `path` (a file under `root`) imports, at any
    depth of the file; relative imports resolved, and `from m import n` counted as
    importing both m and m.n (n may be a submodule)."""
    package = list(path.relative_to(root).parent.parts)
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return found


def imported_packages(path, root=ROOT):
    """The top-level package of every module `path` imports."""
    return {name.split(".")[0] for name in imported_modules(path, root)}


def imports_of(module, path, root=ROOT):
    """The imports of `path` that are `module` or inside it."""
    return sorted(name for name in imported_modules(path, root)
                  if name == module or name.startswith(f"{module}."))


@pytest.mark.parametrize("package, forbidden", [("tasks", {"rl", "scripts"}),
                                                ("rl", {"scripts"})])
def test_package_does_not_import_the_layers_above(package, forbidden):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"no modules found under {package}/"
    wrong = {str(path.relative_to(ROOT)): sorted(imported_packages(path) & forbidden)
             for path in files}
    assert {path: names for path, names in wrong.items() if names} == {}


def test_rl_outside_its_experiments_does_not_import_them():
    experiments = ROOT / "rl" / "experiments"
    files = [path for path in sorted((ROOT / "rl").rglob("*.py"))
             if experiments not in path.parents]
    assert ROOT / "rl" / "runners" / "sweep.py" in files
    wrong = {str(path.relative_to(ROOT)): imports_of("rl.experiments", path) for path in files}
    assert {path: names for path, names in wrong.items() if names} == {}


def test_the_check_sees_imports():
    assert {"tasks", "numpy"} <= imported_packages(ROOT / "rl" / "tabular" / "planning.py")
    assert imports_of("rl.experiments", ROOT / "rl" / "experiments" / "registry.py")


@pytest.mark.parametrize("where, line", [
    ("rl/a.py", "from rl import experiments"),
    ("rl/a.py", "from rl.experiments import common"),
    ("rl/a.py", "import rl.experiments.common as c"),
    ("rl/a.py", "def f():\n    import rl.experiments\n"),
    ("rl/a.py", "from . import experiments"),
    ("rl/a.py", "from .experiments.common import run_seeds"),
    ("rl/svic/a.py", "from ..experiments import common"),
    ("rl/svic/__init__.py", "from .. import experiments"),
])
def test_the_check_sees_every_form_of_an_experiments_import(tmp_path, where, line):
    path = tmp_path / where
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(line + "\n")
    assert imports_of("rl.experiments", path, tmp_path)


@pytest.mark.parametrize("line", ["from rl import sweep", "import rl.experimental",
                                  "from . import sweep", "from .sweep import Experiment"])
def test_the_check_passes_other_imports(tmp_path, line):
    (tmp_path / "rl").mkdir()
    (tmp_path / "rl" / "a.py").write_text(line + "\n")
    assert imports_of("rl.experiments", tmp_path / "rl" / "a.py", tmp_path) == []
