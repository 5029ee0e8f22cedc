"""What a study searches: one `Param` per config field, a float or int range or a set of
choices, read from a TOML table or a flag and checked against the config it searches.

    Param("learning_rate", "float", 0.01, 1.0, log=True)
    Param.from_dict("resolution", {"choices": [[3, 3, 3], [4, 4, 4]]})
    Param.from_flag("int", "num_partitions=2:8")

`Param.check` builds the config at a range's ends (or at each choice) over the base
settings, so a range the config's `__post_init__` refuses fails before any trial runs.
A tuple choice is stored in Optuna as its label ("3,3,3"), which every storage keeps.
"""

import dataclasses
import json
import math
import typing

import numpy as np

from tasks.checks import is_integer, is_real

KINDS = ("float", "int", "categorical")
_SCALARS = (type(None), bool, int, float, str)


def tuples(value):
    """Lists (TOML's and JSON's) as the tuples the configs hold."""
    return tuple(tuples(v) for v in value) if isinstance(value, list) else value


def plain(value):
    """Tuples as lists, for JSON."""
    return [plain(v) for v in value] if isinstance(value, (list, tuple)) else value


def _label(choice):
    """A categorical choice as Optuna stores it: a scalar itself, a tuple as "3,3,3"."""
    return ",".join(map(str, choice)) if isinstance(choice, tuple) else choice


def _admits(annotation, value):
    """Whether a field annotated `annotation` (a type or a union) takes `value`'s type;
    ints go into float fields, bools only into bool fields."""
    kinds = typing.get_args(annotation) or (annotation,)
    if not all(isinstance(k, type) for k in kinds):
        return True         # an annotation this check does not read
    if value is None:
        return type(None) in kinds
    if isinstance(value, (bool, np.bool_)):
        return bool in kinds
    if is_integer(value):
        return int in kinds or float in kinds
    return any(isinstance(value, k) for k in kinds if k is not type(None))


def _type_name(annotation):
    """A field's annotation as code writes it: "float", "str | None"."""
    kinds = typing.get_args(annotation) or (annotation,)
    return " | ".join("None" if k is type(None) else getattr(k, "__name__", str(k))
                      for k in kinds)


@dataclasses.dataclass(frozen=True)
class Param:
    """One searched field: a float or int range [low, high] (log: sampled on a log
    scale), or a categorical set of choices (tuples for tuple fields)."""

    name: str
    kind: str
    low: float | int | None = None
    high: float | int | None = None
    log: bool = False
    choices: tuple = ()

    def __post_init__(self):
        where = f"parameter {self.name}"
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"a parameter needs a field name, got {self.name!r}")
        if self.kind not in KINDS:
            raise ValueError(f"{where}: kind must be one of {KINDS}, got {self.kind!r}")
        if not isinstance(self.log, bool):
            raise ValueError(f"{where}: log must be true or false, got {self.log!r}")
        if self.kind == "categorical":
            if self.low is not None or self.high is not None or self.log:
                raise ValueError(f"{where}: a categorical takes choices, not low/high/log")
            if not isinstance(self.choices, (list, tuple)) or not self.choices:
                raise ValueError(f"{where}: choices must be a non-empty list, "
                                 f"got {self.choices!r}")
            choices = tuple(tuples(c) for c in self.choices)
            for c in choices:
                if not (isinstance(c, _SCALARS) or isinstance(c, tuple) and c
                        and all(isinstance(v, _SCALARS) for v in c)):
                    raise ValueError(f"{where}: a choice must be a number, a string, a bool, "
                                     f"null or a list of those, got {c!r}")
            labels = [_label(c) for c in choices]
            if len(set(map(repr, labels))) != len(labels):
                raise ValueError(f"{where}: choices must be distinct, got {list(choices)}")
            object.__setattr__(self, "choices", choices)
            return
        if self.choices:
            raise ValueError(f"{where}: a {self.kind} range takes low and high, not choices")
        number = is_integer if self.kind == "int" else is_real
        for end in ("low", "high"):
            value = getattr(self, end)
            if not number(value) or not math.isfinite(value):
                raise ValueError(f"{where}: {end} must be a finite "
                                 f"{'integer' if self.kind == 'int' else 'number'}, "
                                 f"got {value!r}")
        if not self.low < self.high:
            raise ValueError(f"{where}: low must be below high, got [{self.low}, {self.high}]")
        if self.log and not self.low > 0:
            raise ValueError(f"{where}: a log range needs low > 0, got low = {self.low}")
        cast = int if self.kind == "int" else float
        object.__setattr__(self, "low", cast(self.low))
        object.__setattr__(self, "high", cast(self.high))

    @property
    def values(self):
        """The values checked against the config: a range's ends, or every choice."""
        return self.choices if self.kind == "categorical" else (self.low, self.high)

    def check(self, config_type, base):
        """ValueError naming this parameter unless `config_type` has the field, it is
        not set in `base`, and the config takes every value of `values` over `base`."""
        where = f"parameter {self.name}"
        hints = typing.get_type_hints(config_type)
        if self.name not in hints or self.name not in {
                f.name for f in dataclasses.fields(config_type)}:
            raise ValueError(f"{where}: unknown {config_type.__name__} field; fields are "
                             f"{sorted(f.name for f in dataclasses.fields(config_type))}")
        if self.name in base:
            raise ValueError(f"{where}: it is set in base as well as searched")
        if self.kind == "float" and not _admits(hints[self.name], 0.5):
            raise ValueError(f"{where}: a float range over a field of type "
                             f"{_type_name(hints[self.name])}; use an int range or choices")
        for value in self.values:
            if not _admits(hints[self.name], value):
                raise ValueError(f"{where}: {value!r} is not a value of its field's type, "
                                 f"{_type_name(hints[self.name])}")
            try:
                config_type(**{**base, self.name: value})
            except (TypeError, ValueError) as error:
                raise ValueError(f"{where}: {config_type.__name__} refuses {value!r}: "
                                 f"{error}") from None

    def suggest(self, trial):
        """The value `trial` samples (a categorical's tuple choice from its label)."""
        if self.kind == "float":
            return trial.suggest_float(self.name, self.low, self.high, log=self.log)
        if self.kind == "int":
            return trial.suggest_int(self.name, self.low, self.high, log=self.log)
        return self.value(trial.suggest_categorical(self.name,
                                                    [_label(c) for c in self.choices]))

    def value(self, stored):
        """The config value of what Optuna stores for this parameter (a label for a tuple)."""
        if self.kind != "categorical":
            return stored
        return next(c for c in self.choices if _label(c) == stored)

    def describe(self):
        if self.kind == "categorical":
            return "one of " + ", ".join(json.dumps(plain(c)) for c in self.choices)
        return f"{self.kind} in [{self.low:g}, {self.high:g}]" + (", log" if self.log else "")

    def to_dict(self):
        if self.kind == "categorical":
            return {"choices": plain(self.choices)}
        return {"type": self.kind, "low": self.low, "high": self.high, "log": self.log}

    @classmethod
    def from_dict(cls, name, data):
        """A parameter from a TOML table: {type = "float" | "int", low, high, log} or
        {choices = [...]} (type "categorical" optional)."""
        if not isinstance(data, dict):
            raise ValueError(f"parameter {name}: must be a table, got {data!r}")
        unknown = sorted(set(data) - {"type", "low", "high", "log", "choices"})
        if unknown:
            raise ValueError(f"parameter {name}: unknown keys {unknown}; a parameter has "
                             f"type, low, high, log or choices")
        kind = data.get("type", "categorical" if "choices" in data else None)
        if kind is None:
            raise ValueError(f"parameter {name}: give type = \"float\" or \"int\" with low "
                             f"and high, or choices")
        return cls(name, kind, data.get("low"), data.get("high"), data.get("log", False),
                   data.get("choices", ()))

    @classmethod
    def from_flag(cls, kind, text):
        """A parameter from a flag's text: "NAME=LOW:HIGH[:log]" for "float" and "int",
        "NAME=V1,V2,..." (JSON values, e.g. [3,3,3],[4,4,4], or plain words) for
        "categorical"."""
        name, equals, rest = text.partition("=")
        name = name.strip()
        if not equals or not name:
            form = "V1,V2,..." if kind == "categorical" else "LOW:HIGH[:log]"
            raise ValueError(f"expected NAME={form}, got {text!r}")
        if kind == "categorical":
            try:
                choices = json.loads(f"[{rest}]")
            except ValueError:
                choices = [part.strip() for part in rest.split(",")]
            return cls(name, kind, choices=tuple(choices))
        parts = [p.strip() for p in rest.split(":")]
        log = len(parts) == 3 and parts[2] == "log"
        if len(parts) not in (2, 3) or len(parts) == 3 and not log:
            raise ValueError(f"parameter {name}: expected LOW:HIGH or LOW:HIGH:log, got {rest!r}")
        try:
            low, high = ((int(p) for p in parts[:2]) if kind == "int"
                         else (float(p) for p in parts[:2]))
        except ValueError:
            raise ValueError(f"parameter {name}: low and high must be "
                             f"{'integers' if kind == 'int' else 'numbers'}, "
                             f"got {rest!r}") from None
        return cls(name, kind, low, high, log)
