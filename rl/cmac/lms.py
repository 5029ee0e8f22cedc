"""The least-mean-square (LMS) rule of Widrow & Hoff (1960), as pure functions.

The chapter's rule for an estimate h_t of a noisy target y'(x(t)):

    h_{t+1} = h_t + β_t ε_t,        ε_t = y'(x(t)) − h_t.

For an approximator that is linear in features φ(x), h(x) = w·φ(x), the same
rule moves the weights along the features, w ← w + β ε φ(x): the form every
CMAC, table and value learner in `rl` uses. The functions here take arrays
with any leading batch shape (runs, samples) and never modify their inputs
unless told to with `out`; the caller computes the error ε from its own
prediction (LMS for supervised targets, TD(0) in `rl.cmac.td` for bootstrapped ones).

A CMAC (`rl.cmac`) is the sparse case: φ(x) counts the P storage elements x
addresses, its prediction is their average w·φ(x)/P, and `sparse_lms` moves each
by β ε, so the prediction at x moves by β ε when the P elements are distinct.
"""

import numpy as np

from tasks.checks import check_real_array, is_real


def lms(estimate, target, learning_rate):
    """One LMS step on estimates themselves: returns (h_{t+1}, ε_t).

    Args:
      estimate: h_t, any shape.
      target: y'(x(t)), broadcastable against `estimate`.
      learning_rate: β_t, broadcastable against `estimate`.

    With β_t = 1/t (t = 1, 2, …) and h_1 arbitrary, h_{t+1} is the mean of the
    first t targets, so it converges to C when the targets are C plus zero-mean
    noise.
    """
    estimate = check_real_array("estimate", estimate)
    target = check_real_array("target", target)
    rate = check_real_array("learning_rate", learning_rate)
    with np.errstate(over="ignore", invalid="ignore"):   # refused below instead
        error = target - estimate
        return _finite(estimate + rate * error), error


def linear_lms(weights, features, error, learning_rate):
    """Dense LMS: returns w + β ε φ(x) for a linear approximator h = w·φ(x).

    Args:
      weights: w, shape (..., M).
      features: φ(x), shape (..., M), broadcastable against `weights`.
      error: ε, shape (...) (one error per weight vector).
      learning_rate: β, scalar or shape (...).
    """
    rate, error = check_real_array("learning_rate", learning_rate), check_real_array("error", error)
    weights, features = check_real_array("weights", weights), check_real_array("features", features)
    with np.errstate(over="ignore", invalid="ignore"):   # refused below instead
        return _finite(weights + (rate * error)[..., None] * features)


def _finite(result):
    """`result` after checking every entry is finite: an LMS step must not overflow."""
    if not np.isfinite(result).all():
        raise ValueError("the LMS step overflows: its result would not be finite (targets, "
                         "errors or learning rates too large, or inputs not finite)")
    return result


def sparse_lms(weights, indices, error, learning_rate, rows=None, out=None):
    """Sparse LMS for binary features: adds β ε to each addressed weight.

    The features are φ_m(x) = how often m appears among a sample's indices, so
    an element addressed twice moves 2 β ε. Increments are applied one after
    another (sample by sample, index by index), so increments that hit one
    element in a call add up exactly as sequential calls would.

    Args:
      weights: w, shape (R, M): R weight vectors (runs, or runs × outputs).
      indices: int array (N, P), entries in [0, M): the elements sample n addresses.
      error: ε, shape (N,).
      learning_rate: β, scalar or shape (N,).
      rows: int array (N,): the weight vector sample n updates; by default
        sample n updates row n (N = R).
      out: if given (for instance `weights` itself), the result is written there
        in place and returned; otherwise a new array is returned.

    Raises:
      ValueError: for shapes that do not fit, indices or rows out of range, or a step
        that would make a weight non-finite (`out` is then left as it was).
    """
    weights = check_real_array("weights", weights)
    indices = np.asarray(indices)
    if weights.ndim != 2 or indices.ndim != 2:
        raise ValueError(
            f"weights must be (R, M) and indices (N, P); got {weights.shape} and {indices.shape}"
        )
    num_rows, num_storage = weights.shape
    num_samples = indices.shape[0]
    rows = np.arange(num_samples) if rows is None else np.asarray(rows)
    for name, value, bound in (("indices", indices, num_storage), ("rows", rows, num_rows)):
        if value.dtype.kind not in "iu":
            raise ValueError(f"{name} must be integers, got dtype {value.dtype}")
        if value.size and (value.min() < 0 or value.max() >= bound):
            raise ValueError(f"{name} must lie in [0, {bound}); got [{value.min()}, {value.max()}]")
    if rows.shape != (num_samples,):
        raise ValueError(f"rows must have shape ({num_samples},), got {rows.shape}")
    rate, error = check_real_array("learning_rate", learning_rate), check_real_array("error", error)
    with np.errstate(over="ignore", invalid="ignore"):   # refused below instead
        step = np.broadcast_to(rate * error, (num_samples,))
    if out is None:
        out = weights.copy()
    elif (not isinstance(out, np.ndarray) or out.shape != weights.shape
          or out.dtype != np.float64 or not out.flags.c_contiguous):
        raise ValueError(f"out must be a C-contiguous float64 array of shape {weights.shape}")
    elif out is not weights:
        out[...] = weights
    flat = indices.astype(np.int64) + (rows.astype(np.int64) * num_storage)[:, None]
    target = out.reshape(-1)
    before = target[flat]
    with np.errstate(over="ignore", invalid="ignore"):
        np.add.at(target, flat, step[:, None])
    if not np.isfinite(target[flat]).all():
        target[flat] = before   # duplicates saved one value each: any order restores
        raise ValueError("the LMS step overflows: an addressed weight would not be finite "
                         "(errors or learning rates too large); nothing was changed")
    return out


def check_targets(value, shape, name="target"):
    """Finite reals of `shape`, a tuple (or an int B: one per run), as float64; raises
    ValueError or TypeError naming `name`."""
    shape = shape if isinstance(shape, tuple) else (shape,)
    value = np.asarray(value)
    if value.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be real numbers, got dtype {value.dtype}")
    if value.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {value.shape}")
    if not np.isfinite(value).all():
        raise ValueError(f"{name} holds NaN or infinite values: {value}")
    return value.astype(float, copy=False)


def check_learning_rate(value, num_runs):
    """β, a scalar or one per run, as float64 (B,) after checking it is finite and >= 0."""
    if is_real(value):
        if not 0 <= value < np.inf:
            raise ValueError(f"learning_rate must be finite and >= 0, got {value!r}")
        return np.full(num_runs, float(value))
    value = np.asarray(value)
    if value.dtype.kind not in "iuf":
        raise TypeError(f"learning_rate must be real, got dtype {value.dtype}")
    if value.shape not in ((), (num_runs,)):
        raise ValueError(
            f"learning_rate must be a scalar or shape ({num_runs},), got {value.shape}")
    if not np.isfinite(value).all() or (value < 0).any():
        raise ValueError(f"learning_rate must be finite and >= 0, got {value}")
    return np.broadcast_to(value.astype(float), (num_runs,)).copy()
