"""The command line every experiment shares: its config's fields as flags, --out.

A bad command line exits with status 2 and one line on stderr that names the flag,
before any work starts and before anything is written.
"""

import argparse
import dataclasses
import pathlib
import re

from rl import io


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line: `prog: error: message`."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def out_directory(text):
    """`text` as a path that is, or can be made, a directory: no file on the way."""
    path = pathlib.Path(text)
    for place in (path, *path.parents):
        if place.exists() or place.is_symlink():
            if not place.is_dir():
                under = "" if place == path else f", so {path} cannot be made"
                raise argparse.ArgumentTypeError(f"{place} is not a directory{under}")
            break
    return path


def add_out(parser, default, help="run directory"):
    parser.add_argument("--out", type=out_directory, default=str(default),
                        help=f"{help} (default: {default})")


def parse_config(config_type, doc, default_out, argv=None):
    """Parses `argv` into a `config_type` (a dataclass of int/float fields) and a run
    directory; creates the directory and writes config.json into it. An invalid
    setting exits as argparse does for bad flags, naming the flag.

    Returns:
      (config, run directory).
    """
    parser = Parser(description=doc.splitlines()[0])
    add_out(parser, default_out)
    defaults = config_type()
    fields = dataclasses.fields(config_type)
    for field in fields:
        parser.add_argument(f"--{field.name.replace('_', '-')}", type=field.type,
                            default=getattr(defaults, field.name),
                            help=f"default: {getattr(defaults, field.name)}")
    args = parser.parse_args(argv)
    try:
        config = config_type(**{f.name: getattr(args, f.name) for f in fields})
    except (TypeError, ValueError) as error:
        changed = [f.name for f in fields if getattr(args, f.name) != getattr(defaults, f.name)]
        flag = _blamed(str(error), changed) or _blamed(str(error), [f.name for f in fields])
        parser.error(f"argument --{flag.replace('_', '-')}: {error}" if flag else str(error))
    return config, io.prepare_run_dir(args.out, config)


def _blamed(message, names):
    """The first of `names` that `message` mentions, by position; None if none."""
    found = [(match.start(), name) for name in names
             for match in [re.search(rf"\b{name}\b", message)] if match]
    return min(found)[1] if found else None
