"""The command line every experiment shares: its config's fields as flags, --out, Ctrl-C.

A bad command line exits with status 2 and one line on stderr that names the flag,
before any work starts and before anything is written. Ctrl-C in a long run exits
with status 130 and one line on stderr (`main_interruptible`). At module level it
imports only the standard library, so scripts/lock.py can use it in `make lock`'s
bare environment.
"""

import argparse
import contextlib
import dataclasses
import pathlib
import re
import sys
import types
import typing

# What a flag of a JSON object of SVICConfig fields takes, and what its default ("") means.
LEARNER_FLAG = ("a JSON object of SVICConfig fields to change, e.g. "
                '\'{"trace": 0.8, "exploration_decay": 1000}\'', "{}, the chapter's SVICConfig")
TUNED_FLAG = ("comma-separated SVICConfig presets to run beside the chapter's settings, "
              "e.g. chapter-a,track", "none")
# What SVICConfig's flags with an empty default take, and what that default means.
SVIC_FLAGS = {"angle_edges": ("the inner boundaries of θ's regions [rad], comma-separated",
                              "none, even regions")}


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


def out_file(text):
    """`text` as a path that is, or can be made, a file: not a directory, and no file
    on the way to it."""
    path = pathlib.Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{path} is a directory, not a file")
    out_directory(path.parent)
    return path


class Interrupted(KeyboardInterrupt):
    """A Ctrl-C that says what the interrupted run kept: `main_interruptible` prints
    `interrupted: <message>`."""


def main_interruptible(main, argv=None):
    """Runs `main(argv)` and returns what it returns. Ctrl-C (KeyboardInterrupt) ends
    it with one line on stderr, `interrupted` (and what was kept, when the script
    raised an `Interrupted` that says so), and exit status 130, without a traceback."""
    try:
        return main(argv)
    except KeyboardInterrupt as error:
        kept = str(error) if isinstance(error, Interrupted) else ""
        print(f"interrupted: {kept}" if kept else "interrupted", file=sys.stderr, flush=True)
        raise SystemExit(130) from None


def seed_list(text):
    """ "0-3" (inclusive), "0,4,9" or a mix: the seeds (`rl.common.seeds.seeds_from_text`)."""
    from rl.common.seeds import seeds_from_text

    try:
        return seeds_from_text(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def add_out(parser, default, help="run directory"):
    parser.add_argument("--out", type=out_directory, default=str(default),
                        help=f"{help} (default: {default})")


def parse_config(config_type, doc, default_out, argv=None, describe=None):
    """Parses `argv` into a `config_type` (a dataclass of int/float fields) and a run
    directory; creates the directory and writes config.json into it. An invalid
    setting exits as argparse does for bad flags, naming the flag. `describe`: as
    `add_config_flags`'.

    Returns:
      (config, run directory).
    """
    from rl.common import io

    parser = Parser(description=doc.splitlines()[0])
    add_out(parser, default_out)
    add_config_flags(parser, config_type, describe=describe)
    args = parser.parse_args(argv)
    config = config_from_args(parser, args, config_type)
    return config, io.prepare_run_dir(args.out, config)


def results_not_written(out):
    """The `Interrupted` of a run stopped before its results were written into `out`."""
    return Interrupted(f"{out} holds its config.json only; no results were written")


def run_experiment(experiment, config, out, total, unit, counts=False, ahead=None,
                   at_most=False):
    """Runs an `rl.experiments` module's `run(config, progress)` under a progress bar of
    `total` `unit`s, then its `write(results, out)`; returns the run directory. The run
    calls `progress(item)` once per unit, or with `counts` `progress(n)` for n units.
    `ahead`: None where `total` is the work the run does, else called on each item
    for the units the run will have done in all, as far as is known then (a seed
    that stops ends its share), the bar's new total; `at_most`: `total` is a ceiling the
    run may stop short of, and the bar says so. Ctrl-C during the run raises
    `results_not_written(out)`."""
    from tqdm import tqdm

    try:
        desc = f"{unit}s (at most)" if at_most else f"{unit}s"
        with tqdm(total=total, desc=desc, unit=unit, leave=False) as bar:
            def progress(item):
                if ahead is not None:
                    bar.total = ahead(item)
                bar.update(item if counts else 1)
            results = experiment.run(config, progress=progress)
    except KeyboardInterrupt:
        raise results_not_written(out) from None
    experiment.write(results, out)
    print(f"wrote {out}")
    return out


class RunSteps:
    """`progress` for a bar over runs stepped together until each ends, as
    `rl.svic.evaluation.evaluate` steps them (`progress(n)`: n runs took a step):
    it counts the runs' steps, and the bar's total is what they will take as far as
    is known, the runs still going to `steps` each (set when the first step shows
    how many there are); `finish()` once they have all ended."""

    def __init__(self, bar, steps):
        self.bar = bar
        self.steps = steps
        self.step = 0

    def __call__(self, stepped):
        self.step += 1
        self.bar.total = self.bar.n + stepped * (self.steps - self.step + 1)
        self.bar.update(stepped)

    def finish(self):
        """The runs have all ended: the total is the steps they took."""
        self.bar.total = self.bar.n
        self.bar.refresh()


@contextlib.contextmanager
def run_steps_bar(time_limit):
    """A progress bar over runs stepped together for up to `time_limit` s each, as
    `rl.svic.evaluation` steps them: yields its `RunSteps`, and finishes it once the
    block ends without an exception."""
    from tqdm import tqdm

    from tasks.cartpole_logic import CONTROL_TIMESTEP

    with tqdm(desc="steps", unit="step", leave=False) as bar:
        steps = RunSteps(bar, round(time_limit / CONTROL_TIMESTEP))
        yield steps
        steps.finish()


def add_controller_flags(parser, trained=False, seed_also=""):
    """--controller, --seed and --kept: what `rl.svic.controllers.load` takes (only a
    training run with `trained`); `seed_also`: what else --seed does, for its help."""
    from rl.svic import controllers

    built_in = "" if trained else f"{' or '.join(controllers.BUILT_IN)}, or "
    parser.add_argument(
        "--controller", required=trained, default=None if trained else "bang-bang",
        help=f"{built_in}a training run: its directory (each seed's kept (b) policy, else "
             "kept (a), else its final one), kept.json, policies.json or checkpoint.json"
             + ("" if trained else " (default: bang-bang)"))
    parser.add_argument("--seed", type=int,
                        help="the trained seed to run (default: the run's first seed that "
                             "has the policy taken)" + seed_also
                             + ("" if trained else "; for random, the actions' stream "
                                "(default: 0)"))
    parser.add_argument("--kept", choices=controllers.KEPT_CHOICES,
                        help="take that kept policy of a run directory or kept.json: b, the "
                             "one whose greedy trial lasted the time limit, or a, the one "
                             "after the learning trial that did (default: b where the seed "
                             "has one, else a, else the final policy)")


def load_controller(parser, args, trained=False):
    """The controller the flags of `add_controller_flags` name, its line (which policy of
    which file) printed; a source that cannot be read (or, with `trained`, a built-in
    one) exits through `parser.error`."""
    from rl.svic import controllers

    if trained and args.controller in controllers.BUILT_IN:
        parser.error(f"argument --controller: {args.controller} is built in; "
                     f"{parser.prog} takes a trained SVIC policy (a training run or its files)")
    try:
        controller = controllers.load(args.controller, seed=args.seed, kept=args.kept)
    except (TypeError, ValueError) as error:
        parser.error(str(error))
    print(f"controller: {controller.taken}", flush=True)
    return controller


def track_limit(text):
    """--track-limit's type: a length in metres, or none (an unbounded track)."""
    if text.strip().lower() == "none":
        return "none"
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected metres or none, got {text!r}") from None


def add_task_flags(parser):
    """--task and the task's options, which a trained controller needs only to match
    its run's own task (`rl.svic.controllers.Controller.task`)."""
    from tasks import cartpole

    parser.add_argument("--task", choices=sorted(cartpole.SUITE),
                        help="the cart-pole task (default: a trained controller's run's "
                             "task, else balance)")
    parser.add_argument("--track-limit", type=track_limit, metavar="METRES",
                        help="|x| at which a trial fails, or none for an unbounded track "
                             "(default: the run's, else the task's)")
    parser.add_argument("--force", type=float, metavar="NEWTONS",
                        help="the bang-bang force F (default: the run's, else the task's)")
    parser.add_argument("--num-actions", type=int, choices=(2, 3),
                        help="3 (+F, -F, none) or 2 (+F, -F) (default: the run's, else the "
                             "task's)")


def task_of(parser, args, controller):
    """(task name, task_kwargs) the controller runs on: its run's own unless the flags of
    `add_task_flags` ask for another, which must be the same task for a trained one
    (else `parser.error`, naming both)."""
    options = {name: getattr(args, name) for name in ("track_limit", "force", "num_actions")
               if getattr(args, name) is not None}
    if options.get("track_limit") == "none":
        options["track_limit"] = None
    try:
        return controller.task(args.task, **options)
    except (TypeError, ValueError) as error:
        parser.error(str(error))


def _blamed(message, names):
    """The first of `names` that `message` mentions, by position; None if none."""
    found = [(match.start(), name) for name in names
             for match in [re.search(rf"\b{name}\b", message)] if match]
    return min(found)[1] if found else None


def _flag_type(field, default):
    """An argparse type for a config field: bools as true/false, tuples as comma lists,
    Optional fields taking "none"."""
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


def shown_default(default):
    """A config default as its flag is written: tuples as comma lists, None as none."""
    if isinstance(default, tuple):
        return ",".join(map(str, default))
    if default is None or isinstance(default, bool):
        return str(default).lower()
    return str(default)


def add_config_flags(parser, config_type, skip=(), describe=None):
    """Adds one flag per field of `config_type` (bools true/false, tuples as comma
    lists, Optional fields accepting none), defaulting to the config's defaults.

    `describe` maps a field to what its flag takes, shown before its default; for a
    field whose default is "" (none or all of something), to (what it takes, what the
    default means). Such a field without a description is a ValueError: its help
    would show an empty default.
    """
    describe = dict(describe or {})
    unknown = set(describe) - {field.name for field in dataclasses.fields(config_type)}
    if unknown:
        raise ValueError(f"describe names no field of {config_type.__name__}: {sorted(unknown)}")
    defaults = config_type()
    for field in dataclasses.fields(config_type):
        if field.name in skip:
            continue
        default = getattr(defaults, field.name)
        text = describe.get(field.name)
        text, shown = text if isinstance(text, tuple) else (text, shown_default(default))
        if not str(shown).strip():
            raise ValueError(f"{config_type.__name__}.{field.name} defaults to {default!r}: "
                             "describe its flag and what that default means")
        parser.add_argument(f"--{field.name.replace('_', '-')}", dest=field.name,
                            type=_flag_type(field, default), default=default,
                            action=_Given, metavar=field.name.upper(),
                            help=f"{text} (default: {shown})" if text else f"default: {shown}")


_GIVEN = "_given_config_flags"     # the namespace's set of the config flags given


class _Given(argparse.Action):
    """Stores a config flag's value and notes that the command line gave it, so that a
    flag set to the config's default still counts as set (`changed_config_flags`)."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        setattr(namespace, _GIVEN, getattr(namespace, _GIVEN, frozenset()) | {self.dest})


def changed_config_flags(args, config_type):
    """The fields of `config_type` whose flags (`add_config_flags`) the command line
    gave, at any value: `--mirror false` on top of a preset with the fold sets it,
    though False is SVICConfig's default. (A flag not given holds the default.)"""
    given = getattr(args, _GIVEN, frozenset())
    return [f.name for f in dataclasses.fields(config_type) if f.name in given]


def config_from_args(parser, args, config_type, base=None, **overrides):
    """The `config_type` the flags of `add_config_flags` name; an invalid setting
    exits through `parser.error` (one line, status 2) naming the flag at fault,
    preferring the flags the user set. With `base` (a config_type, a preset's), a
    flag left at its default takes base's value instead."""
    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(config_type)
              if hasattr(args, f.name)}
    if base is not None:
        changed = changed_config_flags(args, config_type)
        values = {name: value if name in changed else getattr(base, name)
                  for name, value in values.items()}
    try:
        return config_type(**{**values, **overrides})
    except (TypeError, ValueError) as error:
        changed = changed_config_flags(args, config_type)
        flag = _blamed(str(error), changed) or _blamed(str(error), list(values))
        parser.error(f"argument --{flag.replace('_', '-')}: {error}" if flag else str(error))
