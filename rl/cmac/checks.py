"""Argument checks of `rl.cmac`: each returns the value as the kernels take it, or raises
a ValueError or TypeError that names it."""

import numpy as np

from tasks.checks import check_indices, check_real_array


def float_tuple(name, values):
    """`values` as a tuple of floats after checking it is a non-empty finite sequence."""
    array = check_real_array(name, values)
    if array.ndim != 1 or array.size == 0 or not np.isfinite(array).all():
        raise ValueError(f"{name} must be a non-empty sequence of finite numbers, got {values!r}")
    return tuple(float(v) for v in array)


def check_inputs(x, num_runs, num_dims):
    """`x` as an array after checking it is real, finite and (B, ..., d)."""
    x = np.asarray(x)
    if x.dtype.kind not in "iuf":
        raise TypeError(f"x must be a real array, got dtype {x.dtype}")
    if x.ndim < 2 or x.shape[0] != num_runs or x.shape[-1] != num_dims:
        raise ValueError(f"x must have shape (B={num_runs}, ..., d={num_dims}); got {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError("x holds NaN or infinite values")
    return x


def check_runs(runs, num_runs):
    """`runs` as distinct run indices, int64 (R,), R >= 1."""
    runs = check_indices("runs", runs, num_runs)
    if runs.size == 0:
        raise ValueError("runs must name at least one run")
    return runs


def check_weights(value, shape, limit):
    """`value` as float64 of `shape`, every |w| <= limit."""
    value = check_real_array("weights", value)
    if value.shape != shape:
        raise ValueError(f"weights must have shape {shape}, got {value.shape}")
    if not (np.abs(value) <= limit).all():
        raise ValueError(f"weights must be finite with |w| <= {limit:.4g} (max float "
                         "/ num_partitions, so that predictions are finite)")
    return value


def check_output(output, shape, num_outputs):
    """The output each sample updates, int64 of `shape` (zeros without outputs)."""
    if num_outputs is None:
        if output is not None:
            raise ValueError("this CMAC has no outputs; leave output=None")
        return np.zeros(shape, dtype=np.int64)
    if output is None:
        raise ValueError(f"this CMAC has {num_outputs} outputs; pass output, int {shape}")
    output = np.asarray(output)
    if output.dtype.kind not in "iu":
        raise TypeError(f"output must be integers, got dtype {output.dtype}")
    if output.shape != shape:
        raise ValueError(f"output must have shape {shape}, got {output.shape}")
    if output.min() < 0 or output.max() >= num_outputs:
        raise ValueError(f"output must lie in [0, {num_outputs}), got {output}")
    return output.astype(np.int64)


def unit_array(name, value, num_runs):
    """`value` as float64 (B,) in [0, 1], from a scalar or (B,)."""
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be real numbers, got {value!r}")
    if array.shape not in ((), (num_runs,)):
        raise ValueError(f"{name} must be a scalar or have shape ({num_runs},), got {array.shape}")
    array = np.broadcast_to(array.astype(float), (num_runs,))
    if not ((array >= 0) & (array <= 1)).all():
        raise ValueError(f"{name} must lie in [0, 1], got {value!r}")
    return np.ascontiguousarray(array)


def bool_array(name, value, num_runs):
    """`value` after checking it is a bool array (B,)."""
    array = np.asarray(value)
    if array.dtype != bool or array.shape != (num_runs,):
        raise ValueError(f"{name} must be bool of shape ({num_runs},), got {array.dtype} "
                         f"of shape {array.shape}")
    return array


def check_traces(traces, trace_decay, shape):
    """`td_update`'s traces, flat, and their decay (B,): empty arrays without traces."""
    if traces is None:
        if trace_decay is not None:
            raise ValueError("trace_decay needs traces")
        return np.empty(0), np.empty(0)
    if (not isinstance(traces, np.ndarray) or traces.shape != shape
            or traces.dtype != np.float64 or not traces.flags.c_contiguous):
        raise ValueError(f"traces must be a C-contiguous float64 array of shape {shape}")
    return traces.reshape(-1), unit_array("trace_decay", trace_decay, shape[0])
