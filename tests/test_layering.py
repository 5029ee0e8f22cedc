"""The packages depend one way only: scripts -> rl -> tasks; inside `rl` each package
imports only the packages its row of `RL_PACKAGES` names (nothing outside
`rl/experiments/` imports `rl.experiments`: the runners take the experiment they run as
a value); and no module imports or reads a private name (`_x`) of another module of the
lab. Read from the real files."""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]

# What each package of `rl` may import of the others: the learners' parts below the
# learners, the learners below the runners' experiments, the runners and the tuner apart
# from every learner. A new package needs a row.
RL_PACKAGES = {
    "rl.common": set(),
    "rl.cmac": {"rl.common"},
    "rl.tabular": {"rl.common"},
    "rl.true_model": {"rl.common"},
    "rl.svic": {"rl.cmac", "rl.common", "rl.tabular"},
    "rl.ase_ace": {"rl.common", "rl.svic"},
    "rl.model_control": {"rl.cmac", "rl.common", "rl.svic"},
    "rl.runners": {"rl.common"},
    "rl.baselines": set(),
    "rl.tune": {"rl.common", "rl.runners"},
    "rl.experiments": {"rl.ase_ace", "rl.baselines", "rl.cmac", "rl.common", "rl.model_control",
                       "rl.runners", "rl.svic", "rl.tabular", "rl.true_model"},
}
# The lab's own top-level modules and packages, whose private names stay private: `rl`,
# `tasks`, and what `scripts/` and `tests/` import from their own folders.
LAB = {"rl", "tasks", "cli", "benchmarks", "script_helpers", "live_helpers", "gym_helpers",
       "browser_helpers", "conftest"}
# A named tuple's own API, public despite its underscore.
NAMED_TUPLE_API = {"_asdict", "_field_defaults", "_fields", "_make", "_replace"}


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


def rl_package(module):
    """The package of `rl` a dotted module name belongs to (rl.svic for rl.svic.rules,
    rl.ase_ace for the module rl.ase_ace), or None outside `rl`."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "rl" and len(parts) > 1 else None


def test_every_package_of_rl_has_a_row():
    found = {rl_package(".".join(path.relative_to(ROOT).with_suffix("").parts))
             for path in (ROOT / "rl").rglob("*.py") if path.name != "__init__.py"
             or path.parent != ROOT / "rl"}
    assert found == set(RL_PACKAGES)


def test_packages_of_rl_import_only_the_packages_below_them():
    wrong = {}
    for path in sorted((ROOT / "rl").rglob("*.py")):
        if path.parent == ROOT / "rl" and path.name == "__init__.py":
            continue
        own = rl_package(".".join(path.relative_to(ROOT).with_suffix("").parts))
        used = {rl_package(name) for name in imported_modules(path)} - {None, own, "rl.__init__"}
        # `from rl import x` counts rl.x; `import rl` alone is no package
        if used - RL_PACKAGES[own]:
            wrong[str(path.relative_to(ROOT))] = sorted(used - RL_PACKAGES[own])
    assert wrong == {}


def private_names(path, root=ROOT):
    """`module:name` for each private name (`_x`, not a dunder) that `path` imports from
    a module of the lab (`LAB`, or a relative import), or reads as an attribute of a
    module of the lab it imported (`kernels._table`)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    def private(name):
        return name.startswith("_") and not name.startswith("__") and name not in NAMED_TUPLE_API
    modules, found = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            source = "." * node.level + (node.module or "")
            if not (node.level or source.split(".")[0] in LAB):
                continue
            for alias in node.names:
                if private(alias.name):
                    found.append(f"{source}:{alias.name}")
                else:
                    modules[alias.asname or alias.name] = f"{source}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in LAB:
                    modules[alias.asname or alias.name.split(".")[0]] = alias.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and private(node.attr)
                and isinstance(node.value, ast.Name) and node.value.id in modules):
            found.append(f"{modules[node.value.id]}:{node.attr}")
    return found


def test_no_module_uses_a_private_name_of_another():
    files = [path for top in ("rl", "tasks", "scripts", "tests")
             for path in sorted((ROOT / top).rglob("*.py"))]
    wrong = {str(path.relative_to(ROOT)): names for path in files
             if (names := private_names(path))}
    assert wrong == {}


# Private attributes of another library's objects the lab must read, with why.
FOREIGN_PRIVATE = {
    # concurrent.futures has no public way to stop a pool's running workers
    ("rl/runners/pool.py", "_processes"),
}


def private_attributes(path):
    """Each private attribute (`obj._x`, not a dunder or a named tuple's API) that
    `path` reads of an object other than `self` or `cls`."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    return sorted({node.attr for node in ast.walk(tree)
                   if isinstance(node, ast.Attribute) and node.attr.startswith("_")
                   and not node.attr.startswith("__") and node.attr not in NAMED_TUPLE_API
                   and not (isinstance(node.value, ast.Name)
                            and node.value.id in ("self", "cls"))})


def test_no_library_module_reads_another_objects_private_attributes():
    files = [path for top in ("rl", "tasks", "scripts")
             for path in sorted((ROOT / top).rglob("*.py"))]
    found = {(str(path.relative_to(ROOT)), name) for path in files
             for name in private_attributes(path)}
    assert found == FOREIGN_PRIVATE


@pytest.mark.parametrize("text, found", [
    ("from rl.cmac.kernels import _table", ["rl.cmac.kernels:_table"]),
    ("from rl.cmac.kernels import (a,\n    _b)", ["rl.cmac.kernels:_b"]),
    ("from .files import _read", [".files:_read"]),
    ("from tasks import cartpole\ncartpole._centre_floor(1)", ["tasks.cartpole:_centre_floor"]),
    ("import rl.cmac.kernels as k\nk._table", ["rl.cmac.kernels:_table"]),
    ("from cli import _flag", ["cli:_flag"]),
    ("def f():\n    from rl.svic import rules\n    return rules._x", ["rl.svic.rules:_x"]),
])
def test_the_check_sees_private_names(tmp_path, text, found):
    path = tmp_path / "a.py"
    path.write_text(text + "\n")
    assert private_names(path, tmp_path) == found


@pytest.mark.parametrize("text", [
    "from numpy import _core", "import threading\nthreading._DummyThread",
    "from rl.svic import rules\nrules.__name__", "record._replace(a=1)",
    "from rl.svic import TrialRecord\nTrialRecord._fields",
    "from collections import namedtuple as _nt", "self._x = 1",
])
def test_the_check_passes_public_names_and_other_libraries(tmp_path, text):
    path = tmp_path / "a.py"
    path.write_text(text + "\n")
    assert private_names(path, tmp_path) == []
