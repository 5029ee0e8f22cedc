"""The tests mirror the code: every module of `rl` and `tasks` has its tests where a
reader looks for them, in the same folder under tests/, in a file named after it."""

import ast
import collections
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
TESTS = ROOT / "tests"


def library_modules():
    """Every module of `rl` and `tasks` that holds code of its own: an `__init__.py`
    counts only where it defines a function or a class (`tasks.load`)."""
    for top in ("rl", "tasks"):
        for path in sorted((ROOT / top).rglob("*.py")):
            if path.name == "__init__.py" and not any(
                    isinstance(node, (ast.FunctionDef, ast.ClassDef))
                    for node in ast.parse(path.read_text(encoding="utf-8")).body):
                continue
            yield path


def accepted_names(path):
    """The names a test file of module `path` may have: test_<module>.py or
    test_<package>_<module>.py, each with any `_suffix` (test_cmac_core_pins.py); an
    `__init__.py` is tested as its package."""
    relative = path.relative_to(ROOT)
    stem = relative.parent.name if path.name == "__init__.py" else path.stem
    package = relative.parent.name
    return [f"test_{stem}", f"test_{package}_{stem}"]


def mirrored_tests(module):
    """The test files of `module`: in its folder's mirror under tests/ (its package's
    parent's, for an `__init__.py` below the top), named as `accepted_names` says."""
    relative = module.relative_to(ROOT)
    folder = TESTS / (relative.parent.parent if module.name == "__init__.py" and
                      relative.parent.parent != pathlib.Path(".") else relative.parent)
    names = accepted_names(module)
    return sorted(test.name for test in folder.glob("test_*.py")
                  if any(test.stem == name or test.stem.startswith(name + "_") for name in names))


def test_every_library_module_has_a_test_file_named_after_it():
    missing = [str(path.relative_to(ROOT)) for path in library_modules()
               if not mirrored_tests(path)]
    assert missing == []


def test_test_files_have_unique_names():
    """pytest imports test files by their names alone (no packages under tests/)."""
    names = collections.Counter(path.name for path in TESTS.rglob("*.py"))
    assert [name for name, count in names.items() if count > 1] == []


def test_the_check_finds_tests_by_folder_and_name():
    assert mirrored_tests(ROOT / "tasks" / "cartpole_batch.py") == ["test_cartpole_batch.py"]
    assert "test_tasks.py" in mirrored_tests(ROOT / "tasks" / "__init__.py")
    assert mirrored_tests(ROOT / "rl" / "ase_ace.py") == ["test_ase_ace.py"]
