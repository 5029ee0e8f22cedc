"""What every script's command line promises, checked over every script in scripts/:
an --out that cannot be written is one line and exit 2 before any work, and every
flag's help shows its real default or says nothing of one."""

import argparse
import importlib
import pathlib
import re
import sys

import pytest

SCRIPTS = pathlib.Path(__file__).resolve().parents[2] / "scripts"
sys.path.insert(0, str(SCRIPTS))

# Every file of scripts/ that runs as a script (the others are modules they share).
NAMES = sorted(path.stem for path in SCRIPTS.glob("*.py")
               if 'if __name__ == "__main__":' in path.read_text(encoding="utf-8"))
# Scripts whose --out is one file (with the suffix it takes), not a run directory.
FILE_OUT = {"render_rollout": ".mp4", "lock": ".lock", "evaluate": ".json"}
# Scripts without --out, and why.
NO_OUT = {"watch": "serves a live view, writes nothing",
          "results_pages": "writes the site's results pages, each where the site has it"}


class Parsed(Exception):
    """Raised in place of parsing: the parser a script built."""


def script_parser(name, monkeypatch):
    """The ArgumentParser script `name` builds in main(), before it parses anything."""
    def stop(parser, *args, **kwargs):
        raise Parsed(parser)

    module = importlib.import_module(name)
    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", stop)
    with pytest.raises(Parsed) as parsed:
        module.main([])
    monkeypatch.undo()
    return parsed.value.args[0]


def options(parser):
    return [a for a in parser._actions if a.option_strings and a.dest != "help"]


def test_the_scripts_are_found():
    assert {"train_svic", "figure_1_4", "lock", "watch", "render_rollout"} <= set(NAMES)
    assert set(FILE_OUT) | set(NO_OUT) <= set(NAMES)


def refused(capsys, main, argv):
    """main(argv)'s exit status and its stderr, which must be one line."""
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return exit_.value.code, err


@pytest.mark.parametrize("name", NAMES)
def test_an_out_that_cannot_be_written_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch,
                                                              name):
    flags = {flag for action in options(script_parser(name, monkeypatch))
             for flag in action.option_strings}
    if "--out" not in flags:
        assert name in NO_OUT, f"{name} has no --out: list it in NO_OUT with the reason"
        return
    main = importlib.import_module(name).main
    blocker = tmp_path / "a_file"
    blocker.write_text("keep")
    suffix = FILE_OUT.get(name, "")
    # A run directory cannot be a file; a file cannot be a directory; neither lies under a file.
    cases = [blocker / f"sub{suffix}", blocker / "deeper" / f"sub{suffix}"]
    cases.append(tmp_path if name in FILE_OUT else blocker)
    for out in cases:
        status, err = refused(capsys, main, ["--out", str(out)])
        assert status == 2 and "--out" in err, err
        assert str(tmp_path if out == tmp_path else blocker) in err, err
    assert [p.name for p in tmp_path.iterdir()] == ["a_file"]
    assert blocker.read_text() == "keep"


def shown(parser, action):
    """An option's help as --help prints it."""
    return " ".join(parser._get_formatter()._expand_help(action).split())


def has_a_default(action):
    """Whether the option does something when it is not given: a value, not None, not an
    on/off switch, not the empty start of a repeatable one."""
    if action.default in (None, argparse.SUPPRESS) or action.nargs == 0:
        return False
    return not (isinstance(action, argparse._AppendAction) and action.default == [])


@pytest.mark.parametrize("name", NAMES)
def test_every_flag_shows_its_default_or_none_at_all(monkeypatch, name):
    parser = script_parser(name, monkeypatch)
    wrong = {}
    for action in options(parser):
        text, flag = shown(parser, action), action.option_strings[-1]
        for value in re.findall(r"default:\s*([^,;)]*)", text):
            if value.strip() in ("", "None", "''", '""'):
                wrong[flag] = text
        if has_a_default(action) and "default:" not in text:
            wrong[flag] = text or "(no help)"
    assert wrong == {}


def test_a_description_is_required_for_an_empty_default():
    import dataclasses

    import cli

    @dataclasses.dataclass(frozen=True)
    class Config:
        names: str = ""

    with pytest.raises(ValueError, match="describe its flag"):
        cli.add_config_flags(cli.Parser(), Config)
    parser = cli.Parser()
    cli.add_config_flags(parser, Config, describe={"names": ("comma-separated names", "all")})
    assert "comma-separated names (default: all)" in parser.format_help()
