"""Checks of scalar arguments shared by configs and entry points, tasks and learners alike."""

import math
import numbers

import numpy as np


def is_real(value):
    """Whether `value` is one real number (int or float, numpy's too), not a bool or a string."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def is_integer(value):
    """Whether `value` is one integer (Python's or numpy's), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def check_count(name, value, minimum=1, maximum=None):
    """Returns `value` as an int after checking it is an integer >= `minimum` (and
    <= `maximum` if given)."""
    if not is_integer(value):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be an integer <= {maximum}, got {value!r}")
    return int(value)


def check_real_array(name, value, dtype=np.float64):
    """`value` as a `dtype` array (None: its own) after checking that it holds real numbers:
    a complex, boolean, object or string array (or a ragged list) is a TypeError naming `name`."""
    try:
        array = np.asarray(value)
    except ValueError as error:     # ragged nesting
        raise TypeError(f"{name} must be a rectangular array of real numbers: {error}") from None
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold real numbers, got an array of dtype {array.dtype}")
    return array if dtype is None else array.astype(dtype, copy=False)


def check_seed(name, value, generators=(np.random.Generator,), limit=None):
    """`value` after checking it is None, an integer seed >= 0 (below `limit` if given;
    not a bool) or an instance of `generators`; TypeError or ValueError naming `name`."""
    if value is None or isinstance(value, generators):
        return value
    if not is_integer(value):
        kinds = " or ".join(f"a numpy.random.{kind.__name__}" for kind in generators)
        raise TypeError(f"{name} must be None, an integer seed or {kinds}, got {value!r}")
    if value < 0 or (limit is not None and value >= limit):
        bound = f"[0, {limit})" if limit is not None else ">= 0"
        raise ValueError(f"{name} must be a seed in {bound}, got {value!r}")
    return value


def positive_number(name, value, allow_inf=False):
    """`value` as a float, checked to be a positive real number, finite unless
    `allow_inf`; TypeError or ValueError naming `name` otherwise."""
    if not is_real(value):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:       # an integer beyond the floats
        number = math.inf if value > 0 else -math.inf
    if not (number > 0 and (allow_inf or math.isfinite(number))):
        allowed = "positive (inf allowed)" if allow_inf else "positive and finite"
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return number


def nonnegative_number(name, value):
    """`value` as a float, checked to be a finite real number ≥ 0; TypeError or
    ValueError naming `name` otherwise."""
    if value == 0 and is_real(value):
        return 0.0
    return positive_number(name, value)


def check_indices(name, value, size):
    """`value` as int64 (n,) after checking it is a 1-D sequence of distinct indices in
    [0, size) (TypeError for another shape or type, ValueError for the values)."""
    array = np.asarray(value)
    if array.ndim != 1 or array.dtype.kind not in "iu" and array.size:
        raise TypeError(f"{name} must be a 1-D sequence of indices, got {value!r}")
    array = array.astype(np.int64)
    if array.size and (array.min() < 0 or array.max() >= size):
        raise ValueError(f"{name} must lie in [0, {size}), got {value!r}")
    if np.unique(array).size != array.size:
        raise ValueError(f"{name} must be distinct, got {value!r}")
    return array


def check_seeds(seeds):
    """`seeds` as a tuple of ints after checking it is a non-empty sequence of
    distinct integers >= 0, one learner each (ValueError otherwise)."""
    seeds = list(seeds) if not isinstance(seeds, (str, bytes)) else seeds
    if not isinstance(seeds, list) or not seeds or not all(
            is_integer(s) and s >= 0 for s in seeds):
        raise ValueError(f"seeds must be a non-empty sequence of integers >= 0, got {seeds!r}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must be distinct, got {seeds!r}")
    return tuple(int(s) for s in seeds)
