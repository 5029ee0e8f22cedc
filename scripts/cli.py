"""The command line every experiment shares: its config's fields as flags, --out."""

import argparse
import dataclasses
import pathlib

from rl import io


def parse_config(config_type, doc, default_out, argv=None):
    """Parses `argv` into a `config_type` (a dataclass of int/float fields) and a run
    directory; creates the directory and writes config.json into it. An invalid
    setting exits with the config's message, as argparse does for bad flags.

    Returns:
      (config, run directory).
    """
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path(default_out),
                        help=f"run directory (default: {default_out})")
    defaults = config_type()
    for field in dataclasses.fields(config_type):
        parser.add_argument(f"--{field.name.replace('_', '-')}", type=field.type,
                            default=getattr(defaults, field.name),
                            help=f"default: {getattr(defaults, field.name)}")
    args = parser.parse_args(argv)
    try:
        config = config_type(**{f.name: getattr(args, f.name)
                                for f in dataclasses.fields(config_type)})
    except (TypeError, ValueError) as error:
        parser.error(str(error))
    return config, io.prepare_run_dir(args.out, config)


def _flag_type(field, default):
    """An argparse type for a config field: bools as true/false, tuples as comma lists,
    Optional fields taking "none"."""
    import types
    import typing

    def number(text):
        return int(text) if text.strip().lstrip("+-").isdigit() else float(text)

    def boolean(text):
        value = text.strip().lower()
        if value in ("true", "yes", "1"):
            return True
        if value in ("false", "no", "0"):
            return False
        raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")

    def tuple_of_numbers(text):
        return tuple(number(part) for part in text.split(",") if part.strip())

    kind = field.type
    optional = False
    if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union:
        args = [a for a in typing.get_args(kind) if a is not type(None)]
        optional, kind = True, args[0]
    base = {bool: boolean, tuple: tuple_of_numbers, int: int, float: number,
            str: str}.get(kind if isinstance(kind, type) else type(default), str)
    if not optional:
        return base

    def maybe(text):
        return None if text.strip().lower() == "none" else base(text)
    return maybe


def add_config_flags(parser, config_type, skip=()):
    """Adds one flag per field of `config_type` (bools true/false, tuples as comma
    lists, Optional fields accepting none), defaulting to the config's defaults."""
    defaults = config_type()
    for field in dataclasses.fields(config_type):
        if field.name in skip:
            continue
        default = getattr(defaults, field.name)
        shown = ",".join(map(str, default)) if isinstance(default, tuple) else default
        parser.add_argument(f"--{field.name.replace('_', '-')}", dest=field.name,
                            type=_flag_type(field, default), default=default,
                            metavar=field.name.upper(), help=f"default: {shown}")


def config_from_args(parser, args, config_type, **overrides):
    """The `config_type` the flags of `add_config_flags` name; an invalid setting
    exits through `parser.error` (one line, status 2)."""
    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(config_type)
              if hasattr(args, f.name)}
    try:
        return config_type(**{**values, **overrides})
    except (TypeError, ValueError) as error:
        parser.error(str(error))
