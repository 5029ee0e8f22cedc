"""Every code block of the README and the guides runs as written and shows what the page says.

The rules (docs/guides/extending.md, "Writing documentation"):
- a ```python block runs as a script in a fresh folder, printing something and throwing no
  result away; a ```text block right after it is what it prints (`...` matches anything);
- a block whose first line is `# file: NAME` is written to NAME in that folder first;
- a ```console block's `$ ` lines run in order in one folder (the repository's scripts/,
  examples/ and models/ reachable there), each followed by the output it shows;
- a ```sh block is too long for the suite: its `make` targets must exist and each
  `python scripts/X.py` must name a script that takes every flag it is given.
Every `rl.x` / `tasks.x` a page names in backticks exists.
"""

import ast
import contextlib
import doctest
import functools
import gc
import importlib
import io
import os
import pathlib
import re
import runpy
import shlex
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "docs" / "index.md",
         *sorted((ROOT / "docs" / "guides").glob("*.md"))]
FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)
FILE_LINE = re.compile(r"#\s*file:\s*(\S+)\s*\n")
# A console command that is one of the lab's scripts and no more (no pipe, redirection or
# chain): it runs in this process, as its shell command would, without a new interpreter's
# seconds of imports.
SCRIPT_COMMAND = re.compile(r"python3? (scripts/\w+\.py)((?: [^|;&<>`$]*)?)")

# What a ```sh block may run: make targets, the lab's scripts, and the commands around them.
SH_COMMANDS = {"make", "python", "python3", "git", "cd", "pip", "export"}
CHECKER = doctest.OutputChecker()
OPTIONS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def name(page):
    return str(page.relative_to(ROOT))


@functools.cache
def blocks(page):
    """[(language, body, expected output or None)] of `page`, in order: a ```text block
    that follows a ```python block with only blank lines between is its output."""
    text = page.read_text()
    found = list(FENCE.finditer(text))
    out = []
    for i, match in enumerate(found):
        expected = None
        if match[1] == "python" and i + 1 < len(found):
            after = found[i + 1]
            if after[1] == "text" and not text[match.end():after.start()].strip():
                expected = after[2]
        out.append((match[1], match[2], expected))
    return out


def files(page):
    """{name: text} of the page's `# file: NAME` blocks."""
    return {m[1]: body[m.end():] for _, body, _ in blocks(page)
            if (m := FILE_LINE.match(body))}


def cases(language):
    return [pytest.param(page, i, id=f"{name(page)}#{i}")
            for page in PAGES for i, block in enumerate(blocks(page)) if block[0] == language]


def matches(expected, got):
    return CHECKER.check_output(expected.rstrip() + "\n", got.rstrip() + "\n", OPTIONS)


def prepare(folder, page):
    for file_name, text in files(page).items():
        (folder / file_name).write_text(text)
    for shared in ("scripts", "examples", "models"):
        if (ROOT / shared).exists():
            (folder / shared).symlink_to(ROOT / shared)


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
    """Lines of expression statements that are neither calls nor docstrings: in a script
    they show nothing."""
    return [node.lineno for node in ast.walk(tree)
            if isinstance(node, ast.Expr) and not isinstance(node.value, ast.Call)
            and not (isinstance(node.value, ast.Constant) and isinstance(node.value.value, str))]


@pytest.mark.parametrize("page, index", cases("python"))
def test_python_block_runs_and_prints_what_the_page_shows(page, index, tmp_path, monkeypatch,
                                                          capsys):
    _, body, expected = blocks(page)[index]
    prepare(tmp_path, page)
    monkeypatch.chdir(tmp_path)
    tree = ast.parse(body)
    assert bare_expressions(tree) == [], "print these values, or name them"
    discarded = []

    def kept(value, receiver, line):
        if value is not None and value is not receiver:
            discarded.append((line, type(value).__name__))

    code = compile(ast.fix_missing_locations(KeepResults().visit(tree)),
                   f"{name(page)} block {index}", "exec")
    exec(code, {"__name__": "__main__", "__kept__": kept})
    assert discarded == [], "results thrown away: print them, or name them"
    out = capsys.readouterr().out
    assert out.strip(), "the example shows nothing"
    if expected is not None:
        assert matches(expected, out), f"the page shows:\n{expected}\nit printed:\n{out}"


def console_commands(body):
    """[(command, expected output)] of a console block: each `$ ` line (with its `\\`
    continuations) and the lines after it up to the next."""
    commands = []
    for line in body.splitlines():
        if line.startswith("$ "):
            commands.append([line[2:], []])
        elif commands and commands[-1][0].endswith("\\"):
            commands[-1][0] = commands[-1][0][:-1].rstrip() + " " + line.strip()
        elif commands:
            commands[-1][1].append(line)
        else:
            raise AssertionError(f"a console block starts with a `$ ` command, not {line!r}")
    return [(command, "\n".join(lines).strip()) for command, lines in commands]


def closed_as_at_exit():
    """Closes the database connections a script left open, as its process's exit would:
    Optuna keeps a study's SQLite connections (and its -wal and -shm files) open."""
    gc.collect()
    if "sqlalchemy" in sys.modules:
        engines = sys.modules["sqlalchemy"].engine.Engine
        for engine in [o for o in gc.get_objects() if issubclass(type(o), engines)]:
            engine.dispose()


def run_script(script, args):
    """`python SCRIPT ARGS` in this process, its `__main__` block and all: (exit status,
    stdout, stderr)."""
    out, err, argv, path, code = io.StringIO(), io.StringIO(), sys.argv, sys.path, 0
    sys.argv = [script, *args]
    sys.path = [str((ROOT / script).parent), *path]      # as Python puts a script's folder
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            runpy.run_path(str(ROOT / script), run_name="__main__")
    except SystemExit as exit_:
        code = exit_.code if isinstance(exit_.code, int) else 0 if exit_.code is None else 1
        if not isinstance(exit_.code, (int, type(None))):
            err.write(f"{exit_.code}\n")
    finally:
        sys.argv, sys.path = argv, path
        closed_as_at_exit()
    return code, out.getvalue(), err.getvalue()


def run_command(command, folder):
    """(exit status, stdout, stderr) of a console command run in `folder`."""
    script = SCRIPT_COMMAND.fullmatch(command)
    if script is not None:
        return run_script(script[1], shlex.split(script[2]))
    env = {**os.environ, "PATH": f"{pathlib.Path(sys.executable).parent}:{os.environ['PATH']}",
           "PYTHONUNBUFFERED": "1"}
    done = subprocess.run(command, shell=True, cwd=folder, env=env, capture_output=True,
                          text=True, timeout=300)
    return done.returncode, done.stdout, done.stderr


@pytest.mark.parametrize("page, index", cases("console"))
def test_console_block_runs_and_prints_what_the_page_shows(page, index, tmp_path, monkeypatch):
    prepare(tmp_path, page)
    monkeypatch.chdir(tmp_path)
    for command, expected in console_commands(blocks(page)[index][1]):
        code, out, err = run_command(command, tmp_path)
        assert code == 0, f"$ {command}\nexit {code}\n{err}"
        if expected:
            assert matches(expected, out), (
                f"$ {command}\nthe page shows:\n{expected}\nit printed:\n{out}")


@functools.cache
def make_targets():
    return set(re.findall(r"^([\w.-]+):", (ROOT / "Makefile").read_text(), re.M))


@functools.cache
def script_flags(script):
    """The flags `python scripts/X.py --help` lists."""
    code, out, err = run_script(script, ["--help"])
    assert code == 0, f"{script} --help: exit {code}\n{err}"
    return set(re.findall(r"(?<![\w-])(--[a-z][\w-]*)", out))


def sh_commands(body):
    """Each command of a sh block: lines joined at `\\`, comments and `&&` chains split."""
    text = re.sub(r"\\\n\s*", " ", body)
    for line in text.splitlines():
        line = line.split(" #")[0].strip()
        if line and not line.startswith("#"):
            yield from (part.strip() for part in line.split("&&"))


@pytest.mark.parametrize("page, index", cases("sh"))
def test_sh_block_names_real_targets_scripts_and_flags(page, index):
    for command in sh_commands(blocks(page)[index][1]):
        words = [w for w in shlex.split(command) if not re.match(r"[A-Z_]+=", w)]
        words[0] = words[0].removeprefix(".venv/bin/")      # the project's own Python
        assert words[0] in SH_COMMANDS, f"{command!r}: a sh block runs {sorted(SH_COMMANDS)}"
        if words[0] == "make":
            assert set(words[1:]) <= make_targets(), f"{command!r}: no such make target"
        elif words[0].startswith("python") and words[1:2] != ["-m"]:
            script = words[1]
            assert (ROOT / script).is_file(), f"{command!r}: no script {script}"
            flags = {w.split("=")[0] for w in words[2:] if w.startswith("--")}
            assert flags <= script_flags(script), (
                f"{command!r}: {script} takes no {sorted(flags - script_flags(script))}")


# `rl.x`, `tasks.x.y`, `rl.x.Name.attribute`: the pages' references into the packages.
REFERENCES = sorted({(name(page), ref) for page in PAGES for ref in
                     re.findall(r"`((?:rl|tasks)(?:\.[A-Za-z_]\w*)+)", page.read_text())})


@pytest.mark.parametrize("page, reference", REFERENCES)
def test_every_reference_into_the_packages_exists(page, reference):
    parts = reference.split(".")
    for split in range(len(parts), 0, -1):
        try:
            found = importlib.import_module(".".join(parts[:split]))
        except ModuleNotFoundError as error:
            if error.name.split(".")[0] not in ("rl", "tasks"):   # the lab's module needs it
                pytest.skip(f"{reference} needs {error.name}, an extra not installed")
            continue
        for part in parts[split:]:
            assert hasattr(found, part), f"{page}: {reference}: {found!r} has no {part}"
            found = getattr(found, part)
        return
    pytest.fail(f"{page}: {reference}: no such module")


def test_every_gymnasium_id_is_in_the_tasks_guide():
    from tasks import gym

    guide = (ROOT / "docs" / "guides" / "tasks.md").read_text()
    assert [i for i in gym.IDS.values() if f"`{i}`" not in guide] == []


def test_the_rules_read_blocks_as_the_guide_says():
    """The block reader on a page made for it: output pairing, files and commands."""
    page = ROOT / "docs" / "guides" / "extending.md"
    assert page.exists()
    assert console_commands("$ echo a \\\n  b\na b\n$ true\n") == [("echo a b", "a b"),
                                                                    ("true", "")]
    assert list(sh_commands("make test  # the suite\nmake docs && python scripts/x.py --a\n")) \
        == ["make test", "make docs", "python scripts/x.py --a"]
    assert matches("W = ...\nok", "W = 0.25\nok\n")
    assert not matches("W = 0.5", "W = 0.25")
    assert bare_expressions(ast.parse('"""doc"""\nx = 1\nx\nprint(x)\nf(x)')) == [3]
    discarded = []
    tree = KeepResults().visit(ast.parse("[].copy()\nlist().clear()\nprint(1)"))
    exec(compile(ast.fix_missing_locations(tree), "check", "exec"),
         {"__kept__": lambda v, r, line: discarded.append(line) if v is not None else None})
    assert discarded == [1]
