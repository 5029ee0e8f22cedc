"""Every Python example in the README runs as written, pasted into a script, and shows
what it computes; every module and name the README points to exists; every Gymnasium
id is listed in the tasks guide."""

import ast
import importlib
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
TASKS_GUIDE = ROOT / "docs" / "guides" / "tasks.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README, re.S)


class KeepResults(ast.NodeTransformer):
    """Rewrites every call made as a statement (print's aside) to hand its value to
    `__kept__(value, receiver, line)`, the receiver being the object of a method call
    (a method that returns its object, as `SVI.run` does, discards nothing)."""

    def visit_Expr(self, node):
        call = node.value
        if not isinstance(call, ast.Call) or ast.unparse(call.func) == "print":
            return node
        statements, receiver = [], ast.Constant(None)
        if isinstance(call.func, ast.Attribute):
            statements.append(ast.Assign([ast.Name("__receiver__", ast.Store())], call.func.value))
            call.func.value = receiver = ast.Name("__receiver__", ast.Load())
        statements.append(ast.Expr(ast.Call(ast.Name("__kept__", ast.Load()),
                                            [call, receiver, ast.Constant(node.lineno)], [])))
        return [ast.copy_location(statement, node) for statement in statements]


def bare_expressions(tree):
    """Lines of expression statements that are not calls: in a script they show nothing."""
    return [node.lineno for node in ast.walk(tree)
            if isinstance(node, ast.Expr) and not isinstance(node.value, ast.Call)]


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs_as_a_script(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    tree = ast.parse(BLOCKS[index])
    assert bare_expressions(tree) == [], "print these values, or name them"
    discarded = []

    def kept(value, receiver, line):
        if value is not None and value is not receiver:
            discarded.append((line, type(value).__name__))

    code = compile(ast.fix_missing_locations(KeepResults().visit(tree)), f"README block {index}",
                   "exec")
    exec(code, {"__name__": "__main__", "__kept__": kept})
    assert discarded == [], "results thrown away: print them, or name them"
    assert capsys.readouterr().out.strip(), "the example shows nothing"


def test_every_gymnasium_id_is_in_the_tasks_guide():
    from tasks import gym

    guide = TASKS_GUIDE.read_text()
    assert [i for i in gym.IDS.values() if f"`{i}`" not in guide] == []


def references(text):
    """`rl.x`, `tasks.x.y`, `rl.x.Name.attribute`: the text's references into the packages."""
    return sorted(set(re.findall(r"`((?:rl|tasks)(?:\.[A-Za-z_]\w*)+)", text)))


REFERENCES = references(README)


@pytest.mark.parametrize("reference", REFERENCES)
def test_every_reference_into_the_packages_exists(reference):
    parts = reference.split(".")
    for split in range(len(parts), 0, -1):
        try:
            found = importlib.import_module(".".join(parts[:split]))
        except ModuleNotFoundError:
            continue
        for name in parts[split:]:
            assert hasattr(found, name), f"{reference}: {found!r} has no {name}"
            found = getattr(found, name)
        return
    pytest.fail(f"{reference}: no such module")


def test_the_checks_see_what_they_look_for():
    assert bare_expressions(ast.parse("x = 1\nx\nprint(x)\nf(x)")) == [2]
    discarded = []
    tree = KeepResults().visit(ast.parse("[].copy()\nlist().clear()\nprint(1)"))
    exec(compile(ast.fix_missing_locations(tree), "check", "exec"),
         {"__kept__": lambda v, r, line: discarded.append(line) if v is not None else None})
    assert discarded == [1]
    assert references("`tasks.gym` and `rl.cmac.lms.lms`, not rl.x or `tasks`") == [
        "rl.cmac.lms.lms", "tasks.gym"]
