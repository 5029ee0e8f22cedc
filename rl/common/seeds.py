"""Seed lists, one learner (or one policy) per seed, in the forms the lab writes them.

The rule a seed list obeys, a non-empty sequence of distinct integers >= 0, is
`tasks.checks.check_seeds`; this module reads the forms a config value, a TOML file or
a command line takes and checks what they name with it:

    parse_seeds([3, 5])                     (3, 5)
    parse_seeds({"first": 0, "count": 4})   (0, 1, 2, 3)        a range, as a TOML table
    seeds_from_text("0-3,7")                [0, 1, 2, 3, 7]     a command line's --seeds
    SeedRange                               a config's `seed_list` from seeds, first_seed
"""

from tasks.checks import check_count, check_seeds

_FORMS = "a non-empty list of integers >= 0 or {first, count}"


def parse_seeds(value, name="seeds", distinct=True):
    """The seeds `value` names, as a tuple of ints.

    Args:
      value: a sequence of integers >= 0, or a table {"first": f, "count": n} for the
        seeds f, ..., f + n - 1.
      name: the setting's name in the messages ("seeds", "report_seeds", ...).
      distinct: whether a seed may appear once only (False: repeats are kept, as for
        several policies of one seed).

    Raises:
      TypeError: `value` is neither a sequence nor a table (a string is neither).
      ValueError: naming `name` and what is wrong (an empty list, a table with other
        keys, a seed that is no integer >= 0, a repeat where `distinct`).
    """
    if isinstance(value, dict):
        if set(value) != {"first", "count"}:
            raise ValueError(f"{name} as a table must have exactly 'first' and 'count', "
                             f"got {sorted(value)}")
        first = check_count(f"{name}.first", value["first"], minimum=0)
        value = range(first, first + check_count(f"{name}.count", value["count"]))
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise TypeError(f"{name} must be {_FORMS}, got {value!r}")
    seeds = list(value)
    if not seeds:
        raise ValueError(f"{name} must be {_FORMS}, got []")
    try:
        check_seeds(seeds if distinct else _first_of_each(seeds))
    except ValueError as error:
        raise ValueError(f"{name}: {error}") from None
    return tuple(int(s) for s in seeds)


def _first_of_each(values):
    """`values` without repeats, in order. An unhashable value is no integer, so
    `values` as they are then meet `check_seeds`' refusal of it."""
    try:
        return list(dict.fromkeys(values))
    except TypeError:
        return values


def seeds_from_text(text):
    """The seeds a command line names: ranges "0-3" (inclusive), lists "0,4,9" or a mix
    ("0-3,7"), in the order written; ValueError for anything else or for no seed."""
    seeds = []
    try:
        for part in filter(None, (p.strip() for p in text.split(","))):
            low, _, high = part.partition("-")
            seeds += list(range(int(low), int(high) + 1)) if high else [int(low)]
    except ValueError:
        raise ValueError(f"seeds must look like 0-3 or 0,4,9, got {text!r}") from None
    if not seeds:
        raise ValueError("seeds must name at least one seed")
    return seeds


def seeds_as_text(seeds):
    """Seeds as report text, runs of consecutive seeds as first–last in the order given:
    "3200–3215, 116–163" (the way back of `seeds_from_text`, with en dashes)."""
    runs = []
    for seed in seeds:
        if runs and seed == runs[-1][1] + 1:
            runs[-1][1] = seed
        else:
            runs.append([seed, seed])
    return ", ".join(f"{a}–{b}" if b > a else f"{a}" for a, b in runs)


class SeedRange:
    """For an experiment's config with the fields `seeds` (a count) and `first_seed`:
    `seed_list`, the seeds first_seed, ..., first_seed + seeds - 1 it runs, one batch."""

    @property
    def seed_list(self):
        """The seeds first_seed, ..., first_seed + seeds - 1, as a list."""
        return list(range(self.first_seed, self.first_seed + self.seeds))
