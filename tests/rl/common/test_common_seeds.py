"""Seed lists (`rl.common.seeds`): the forms a config, a TOML file and a command line write
them in, each checked by `tasks.checks.check_seeds`, and a config's `seed_list`."""

import dataclasses

import numpy as np
import pytest

from rl.common.seeds import SeedRange, parse_seeds, seeds_as_text, seeds_from_text


def test_a_list_or_a_table_names_the_seeds():
    assert parse_seeds([3, 5, 4]) == (3, 5, 4)
    assert parse_seeds((0,)) == (0,) and parse_seeds(range(2, 5)) == (2, 3, 4)
    assert parse_seeds({"first": 5, "count": 3}) == (5, 6, 7)
    assert all(type(s) is int for s in parse_seeds([np.int64(1), 2]))


def test_repeats_are_kept_where_they_are_allowed():
    with pytest.raises(ValueError, match="seeds: seeds must be distinct, got \\[3, 3\\]"):
        parse_seeds([3, 3])
    assert parse_seeds([3, 3, 1], distinct=False) == (3, 3, 1)
    with pytest.raises(ValueError, match="seeds: seeds must be a non-empty sequence"):
        parse_seeds([3, -1, 3], distinct=False)
    with pytest.raises(ValueError, match="seeds: seeds must be a non-empty sequence"):
        parse_seeds([[1], [1]], distinct=False)


@pytest.mark.parametrize("value, error, message", [
    ([], ValueError, "report_seeds must be a non-empty list of integers >= 0 or {first, count}"),
    ([1, True], ValueError, "report_seeds: seeds must be a non-empty sequence of integers >= 0"),
    ([0, -2], ValueError, "report_seeds: seeds must be a non-empty sequence"),
    ({"first": 0}, ValueError, "report_seeds as a table must have exactly 'first' and 'count', "
                               "got \\['first'\\]"),
    ({"first": -1, "count": 2}, ValueError, "report_seeds.first must be an integer >= 0"),
    ({"first": 0, "count": 0}, ValueError, "report_seeds.count must be an integer >= 1"),
    (3, TypeError, "report_seeds must be a non-empty list of integers >= 0 or {first, count}, "
                   "got 3"),
    ("0-3", TypeError, "report_seeds must be a non-empty list"),
])
def test_a_bad_seed_list_names_the_setting(value, error, message):
    with pytest.raises(error, match=message):
        parse_seeds(value, "report_seeds")


def test_a_command_line_names_ranges_and_lists():
    assert seeds_from_text("0-3") == [0, 1, 2, 3]
    assert seeds_from_text("7, 0-2,9") == [7, 0, 1, 2, 9]
    assert seeds_from_text("5") == [5]
    for text in ("x", "1-y", "-1", "0-3-5"):
        with pytest.raises(ValueError, match=f"seeds must look like 0-3 or 0,4,9, got '{text}'"):
            seeds_from_text(text)
    for text in ("", " , ", "3-1"):
        with pytest.raises(ValueError, match="seeds must name at least one seed"):
            seeds_from_text(text)


@dataclasses.dataclass(frozen=True)
class Config(SeedRange):
    seeds: int = 3
    first_seed: int = 10


def test_a_config_s_seed_list_runs_from_its_first_seed():
    assert Config().seed_list == [10, 11, 12]
    assert Config(seeds=1, first_seed=0).seed_list == [0]
    assert [f.name for f in dataclasses.fields(Config)] == ["seeds", "first_seed"]   # no more


def test_seeds_as_text_joins_runs_of_consecutive_seeds_in_order():
    assert seeds_as_text([3200, 3201, 3202, 116, 117, 5]) == "3200–3202, 116–117, 5"
    assert seeds_as_text(range(0, 64)) == "0–63"
