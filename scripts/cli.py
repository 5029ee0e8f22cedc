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
