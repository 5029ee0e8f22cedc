"""The scalar and array checks every config and entry point shares (`tasks.checks`): what
each accepts, what it returns, and the error that names the value."""

import math

import numpy as np
import pytest

from tasks import checks


def test_is_real_and_is_integer_take_numbers_not_bools_or_strings():
    for value in (1, 1.5, np.float32(2), np.int64(3), math.inf):
        assert checks.is_real(value)
    for value in (True, np.bool_(False), "1", None, 1j, [1]):
        assert not checks.is_real(value)
    for value in (0, -3, np.int8(4), 10**30):
        assert checks.is_integer(value)
    for value in (1.0, True, np.bool_(True), "2", np.float64(2)):
        assert not checks.is_integer(value)


def test_check_count():
    assert checks.check_count("runs", np.int64(3)) == 3
    assert type(checks.check_count("runs", np.int64(3))) is int
    assert checks.check_count("steps", 0, minimum=0) == 0
    with pytest.raises(TypeError, match="runs must be an integer, got 2.0"):
        checks.check_count("runs", 2.0)
    with pytest.raises(ValueError, match="runs must be an integer >= 1, got 0"):
        checks.check_count("runs", 0)
    with pytest.raises(ValueError, match="runs must be an integer <= 4, got 5"):
        checks.check_count("runs", 5, maximum=4)


def test_check_real_array():
    array = checks.check_real_array("x", [[1, 2], [3, 4]])
    assert array.dtype == np.float64 and array.shape == (2, 2)
    assert checks.check_real_array("x", np.arange(3), dtype=None).dtype == np.arange(3).dtype
    for value, match in (([1j], "dtype complex"), ([True], "dtype bool"), (["a"], "dtype <U1"),
                         ([[1], [1, 2]], "rectangular")):
        with pytest.raises(TypeError, match=match):
            checks.check_real_array("x", value)


def test_check_seed():
    generator = np.random.default_rng(0)
    assert checks.check_seed("random", None) is None
    assert checks.check_seed("random", generator) is generator
    assert checks.check_seed("random", 7, limit=8) == 7
    with pytest.raises(TypeError, match="None, an integer seed or a numpy.random.Generator"):
        checks.check_seed("random", 1.0)
    with pytest.raises(TypeError, match="RandomState"):
        checks.check_seed("random", True, generators=(np.random.RandomState,))
    with pytest.raises(ValueError, match=r"seed in \[0, 8\)"):
        checks.check_seed("random", 8, limit=8)
    with pytest.raises(ValueError, match="seed in >= 0"):
        checks.check_seed("random", -1)


def test_positive_and_nonnegative_numbers():
    assert checks.positive_number("rate", 2) == 2.0
    assert type(checks.positive_number("rate", 2)) is float
    assert checks.positive_number("limit", math.inf, allow_inf=True) == math.inf
    assert checks.positive_number("limit", 10**400, allow_inf=True) == math.inf  # past floats
    for value in (0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="rate must be positive and finite"):
            checks.positive_number("rate", value)
    with pytest.raises(ValueError, match=r"positive \(inf allowed\)"):
        checks.positive_number("limit", -math.inf, allow_inf=True)
    with pytest.raises(TypeError, match="rate must be a real number"):
        checks.positive_number("rate", "1")
    assert checks.nonnegative_number("gain", 0) == 0.0
    assert checks.nonnegative_number("gain", 0.5) == 0.5
    for value in (-0.1, math.inf):
        with pytest.raises(ValueError, match="gain"):
            checks.nonnegative_number("gain", value)
    with pytest.raises(TypeError, match="gain"):
        checks.nonnegative_number("gain", False)


def test_check_indices():
    np.testing.assert_array_equal(checks.check_indices("ids", [2, 0], 3), [2, 0])
    assert checks.check_indices("ids", [], 3).dtype == np.int64
    with pytest.raises(TypeError, match="1-D sequence of indices"):
        checks.check_indices("ids", [[0]], 3)
    with pytest.raises(TypeError, match="1-D sequence of indices"):
        checks.check_indices("ids", [0.5], 3)
    with pytest.raises(ValueError, match=r"ids must lie in \[0, 3\)"):
        checks.check_indices("ids", [3], 3)
    with pytest.raises(ValueError, match="ids must be distinct"):
        checks.check_indices("ids", [1, 1], 3)


def test_check_seeds():
    assert checks.check_seeds(range(3)) == (0, 1, 2)
    assert checks.check_seeds([np.int64(5)]) == (5,)
    assert type(checks.check_seeds([np.int64(5)])[0]) is int
    for value in ([], "012", [1.0], [-1], [True]):
        with pytest.raises(ValueError, match="non-empty sequence of integers >= 0"):
            checks.check_seeds(value)
    with pytest.raises(ValueError, match="seeds must be distinct"):
        checks.check_seeds([1, 2, 1])
