"""What a study searches (`rl.tune.space`): a `Param` per config field, its checks
against the config, and its forms in TOML and on the command line."""

import pytest

from rl import tune
from rl.tune.space import Param
from tune_helpers import SVIC, TINY


@pytest.mark.parametrize("param, message", [
    (("bogus", "float", 0.1, 0.5), "parameter bogus: unknown SVICConfig field"),
    (("learning_rate", "float", 0.5, 0.5), "parameter learning_rate: low must be below high"),
    (("learning_rate", "float", 0.0, 0.5, True), "learning_rate: a log range needs low > 0"),
    (("learning_rate", "float", 0.1, 2.0), "learning_rate: SVICConfig refuses 2.0: "
                                           "learning_rate must lie in"),
    (("num_partitions", "int", 0, 4), "parameter num_partitions: SVICConfig refuses 0"),
    (("num_partitions", "float", 1, 4), "num_partitions: a float range over a field of type int"),
    (("offsets", "float", 0.1, 0.5), "offsets: a float range over a field of type str"),
    (("learning_rate", "float", "a", 1.0), "learning_rate: low must be a finite number"),
    (("num_partitions", "int", 1.5, 4), "num_partitions: low must be a finite integer"),
    (("resolution", "categorical", None, None, False, [3, 4]),
     "resolution: 3 is not a value of its field's type, tuple"),
    (("resolution", "categorical", None, None, False, [[3, 3]]),
     "resolution: SVICConfig refuses \\(3, 3\\)"),
    (("offsets", "categorical", None, None, False, ["uniform", "bogus"]),
     "offsets: SVICConfig refuses 'bogus'"),
    (("offsets", "categorical", None, None, False, ["uniform", "uniform"]),
     "offsets: choices must be distinct"),
    (("max_trials", "int", 2, 5), "parameter max_trials: it is the trial budget"),
    (("time_limit", "float", 0.2, 0.5), "parameter time_limit: it is set in base"),
])
def test_a_bad_parameter_is_one_value_error_naming_it(param, message):
    with pytest.raises(ValueError, match=message) as error:
        tune.Tuning(SVIC, [Param(*param)], (0, 1), (10, 11), base=TINY)
    assert "\n" not in str(error.value)


def test_toml_lists_become_the_configs_tuples_and_back():
    assert tune.space.tuples([[3, 3], [4, [5, 6]], "a"]) == ((3, 3), (4, (5, 6)), "a")
    assert tune.space.plain(((3, 3), (4, (5, 6)), "a")) == [[3, 3], [4, [5, 6]], "a"]
    assert tune.space.tuples(0.5) == 0.5 and tune.space.plain("x") == "x"


def test_a_parameter_round_trips_through_its_table():
    for param in (Param("learning_rate", "float", 0.01, 1, log=True),
                  Param("num_partitions", "int", 2, 8),
                  Param("resolution", "categorical", choices=[[3, 3, 3], [4, 4, 4]])):
        assert Param.from_dict(param.name, param.to_dict()) == param
    assert Param("learning_rate", "float", 0.01, 1).low == 0.01
    assert type(Param("num_partitions", "int", 2, 8).high) is int
    assert Param("learning_rate", "float", 0.01, 1, log=True).describe() == (
        "float in [0.01, 1], log")
    assert Param("offsets", "categorical", choices=("uniform", "asymmetric")).describe() == (
        'one of "uniform", "asymmetric"')


def test_a_tuple_choice_is_stored_as_its_label_and_read_back():
    param = Param("resolution", "categorical", choices=[[3, 3, 3], [4, 4, 4]])
    assert param.choices == ((3, 3, 3), (4, 4, 4)) and param.values == param.choices
    assert param.value("4,4,4") == (4, 4, 4)
    assert Param("num_partitions", "int", 2, 8).value(5) == 5
    assert Param("num_partitions", "int", 2, 8).values == (2, 8)


@pytest.mark.parametrize("make, message", [
    (lambda: Param("", "float", 0, 1), "a parameter needs a field name"),
    (lambda: Param("x", "normal", 0, 1), "parameter x: kind must be one of"),
    (lambda: Param("x", "float", 0, 1, log=1), "parameter x: log must be true or false"),
    (lambda: Param("x", "categorical", 0, 1, choices=(1, 2)), "takes choices, not low"),
    (lambda: Param("x", "categorical"), "parameter x: choices must be a non-empty list"),
    (lambda: Param("x", "categorical", choices=({"a": 1},)), "a choice must be a number"),
    (lambda: Param("x", "float", 0, 2, choices=(1,)), "a float range takes low and high"),
    (lambda: Param.from_dict("x", 3), "parameter x: must be a table"),
    (lambda: Param.from_dict("x", {"type": "float", "lo": 0}), "parameter x: unknown keys"),
    (lambda: Param.from_dict("x", {"low": 0, "high": 1}), 'parameter x: give type = "float"'),
    (lambda: Param.from_flag("float", "learning_rate"), "expected NAME=LOW:HIGH\\[:log\\]"),
    (lambda: Param.from_flag("categorical", "=a,b"), "expected NAME=V1,V2,..."),
    (lambda: Param.from_flag("float", "x=0:1:lin"), "parameter x: expected LOW:HIGH or"),
    (lambda: Param.from_flag("int", "x=1.5:3"), "parameter x: low and high must be integers"),
])
def test_a_malformed_parameter_is_one_value_error_naming_it(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_a_parameter_is_checked_against_its_config_over_the_base():
    Param("learning_rate", "float", 0.05, 0.9).check(SVIC.config_type, TINY)
    with pytest.raises(ValueError, match="parameter max_trials: it is set in base"):
        Param("max_trials", "int", 2, 5).check(SVIC.config_type, TINY)
    with pytest.raises(ValueError, match="parameter trace: SVICConfig refuses 1.5"):
        Param("trace", "float", 0.5, 1.5).check(SVIC.config_type, TINY)
