"""Argument checks of `rl.cmac`: each returns the value as the CMAC or its kernels take it,
or raises a ValueError or TypeError that names it."""

import math

import numpy as np

from tasks.checks import check_indices, check_real_array, is_integer, is_real
from rl.cmac.kernels import Samples, Transition
from rl.cmac.lms import check_learning_rate, check_targets

MAX_STORAGE = 1 << 31
_MAX_TABLE_BYTES = 1 << 28
_MAX_WEIGHT_BYTES = 1 << 32


def float_tuple(name, values):
    """`values` as a tuple of floats after checking it is a non-empty finite sequence."""
    array = check_real_array(name, values)
    if array.ndim != 1 or array.size == 0 or not np.isfinite(array).all():
        raise ValueError(f"{name} must be a non-empty sequence of finite numbers, got {values!r}")
    return tuple(float(v) for v in array)


def check_layout(config, offsets) -> dict:
    """The fields of a `rl.cmac.CMACConfig` after checking them, as it keeps them: the
    bounds as floats, `resolution` one int per dimension, the counts as ints. `offsets`
    are the offset kinds there are."""
    lower = float_tuple("lower", config.lower)
    upper = float_tuple("upper", config.upper)
    if len(lower) != len(upper):
        raise ValueError(
            "lower and upper must have one bound per dimension; "
            f"got {len(lower)} and {len(upper)}"
        )
    bad = [i for i, (lo, hi) in enumerate(zip(lower, upper)) if not lo < hi]
    if bad:
        raise ValueError(f"need lower < upper in every dimension; not so in dimensions {bad}")
    resolution = config.resolution
    if is_integer(resolution):
        resolution = (resolution,) * len(lower)
    if not isinstance(resolution, (tuple, list)) or not all(is_integer(r) for r in resolution):
        raise TypeError(f"resolution must be an int or a sequence of ints, got {resolution!r}")
    resolution = tuple(int(r) for r in resolution)
    if len(resolution) != len(lower) or min(resolution) < 1:
        raise ValueError(
            f"resolution must hold {len(lower)} integers >= 1 (one per dimension), "
            f"got {resolution}"
        )
    for name in ("num_partitions", "num_storage", "hash_seed"):
        if not is_integer(getattr(config, name)):
            raise TypeError(f"{name} must be an int, got {getattr(config, name)!r}")
    if config.num_partitions < 1:
        raise ValueError(f"num_partitions must be >= 1, got {config.num_partitions}")
    if not 1 <= config.num_storage <= MAX_STORAGE:
        raise ValueError(f"num_storage must be in [1, 2**31], got {config.num_storage}")
    if config.hash_seed < 0:
        raise ValueError(f"hash_seed must be >= 0, got {config.hash_seed}")
    if config.offsets not in offsets:
        raise ValueError(f"offsets must be one of {offsets}, got {config.offsets!r}")
    if not isinstance(config.hash_per_run, (bool, np.bool_)):
        raise TypeError(f"hash_per_run must be a bool, got {config.hash_per_run!r}")
    spans = [hi - lo for lo, hi in zip(lower, upper)]
    bad = [i for i, (span, r) in enumerate(zip(spans, resolution))
           if not (math.isfinite(span) and math.isfinite(config.num_partitions * r / span))]
    if bad:
        raise ValueError(
            "upper − lower must be finite, and not so small that num_partitions · "
            f"resolution / (upper − lower) overflows; not so in dimensions {bad} "
            f"(lower {lower}, upper {upper})"
        )
    return {"lower": lower, "upper": upper, "resolution": resolution,
            "num_partitions": int(config.num_partitions), "num_storage": int(config.num_storage),
            "hash_seed": int(config.hash_seed), "hash_per_run": bool(config.hash_per_run)}


def check_counts(num_runs, num_outputs):
    """(B, K) of a `CMAC` as ints, K None for no output axis."""
    if not is_integer(num_runs) or num_runs < 1:
        raise ValueError(f"num_runs must be an int >= 1, got {num_runs!r}")
    if num_outputs is not None and (not is_integer(num_outputs) or num_outputs < 1):
        raise ValueError(f"num_outputs must be None or an int >= 1, got {num_outputs!r}")
    return int(num_runs), None if num_outputs is None else int(num_outputs)


def check_initial_value(value, limit):
    """The storage's initial contents as a float, |value| <= limit."""
    if not is_real(value):
        raise TypeError(f"initial_value must be a real number, got {value!r}")
    if not abs(value) <= limit:
        raise ValueError(f"initial_value must be finite with |value| <= {limit:.4g} "
                         f"(max float / num_partitions), got {value!r}")
    return float(value)


def check_size(config, num_runs: int = 1, num_outputs=None) -> int:
    """Raises ValueError if a `CMAC` of these settings (`config` a `rl.cmac.CMACConfig`)
    would need address tables over 256 MiB or weights over 4 GiB; returns the number
    of hash sets it holds (H, the key sets `rl.cmac.kernels.address_table` tabulates)."""
    k = num_outputs or 1
    hashes = num_runs if config.hash_per_run and not config.collision_free else 1
    table_bytes = (8 * hashes * k * config.num_partitions
                   * sum(config.num_partitions * r + 1 for r in config.resolution))
    if table_bytes > _MAX_TABLE_BYTES:
        raise ValueError(
            f"address tables would take {table_bytes / 2**20:.0f} MiB (limit "
            f"{_MAX_TABLE_BYTES / 2**20:.0f}); share the hash across runs "
            "(hash_per_run=False), or use fewer partitions or a coarser resolution"
        )
    weight_bytes = 8 * num_runs * k * config.num_storage
    if weight_bytes > _MAX_WEIGHT_BYTES:
        raise ValueError(f"weights would take {weight_bytes / 2**30:.1f} GiB (limit "
                         f"{_MAX_WEIGHT_BYTES / 2**30:.0f}); use fewer runs, outputs or "
                         "storage elements")
    return hashes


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


def check_samples(x, target, learning_rate, output, num_dims, num_outputs):
    """`CMAC.update`'s arguments, x (B, d) or (B, N, d) already `check_inputs`'ed, as
    `Samples` (flat, run by run), and the shape of its errors, (B,) or (B, N)."""
    if x.ndim > 3:
        raise ValueError(
            f"x must have shape (B={x.shape[0]}, d={num_dims}) or (B, N, d); got {x.shape}")
    shape = x.shape[:-1]
    target = check_targets(target, shape)
    rate = check_learning_rate(learning_rate, x.shape[0])
    output = check_output(output, shape, num_outputs)
    rows = np.ascontiguousarray(x, dtype=float).reshape(-1, x.shape[-1])
    return Samples(rows, output.reshape(-1), np.ascontiguousarray(target).reshape(-1),
                   rate), shape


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


def check_transition(shape, num_outputs, x, output, reward, discount, x_next, learning_rate,
                     active):
    """`CMAC.td_update`'s arguments as a `Transition` for a CMAC of (B, d) = `shape` with
    `num_outputs` outputs; `active` None steps every run."""
    num_runs = shape[0]
    x, x_next = check_inputs(x, *shape), check_inputs(x_next, *shape)
    if x.shape != shape or x_next.shape != shape:
        raise ValueError(f"x and x_next must have shape {shape}; got {x.shape} and "
                         f"{x_next.shape}")
    output = check_output(output, (num_runs,), num_outputs)
    reward = check_targets(reward, (num_runs,), "reward")
    discount = unit_array("discount", discount, num_runs)
    rate = check_learning_rate(learning_rate, num_runs)
    active = (np.ones(num_runs, bool) if active is None
              else bool_array("active", active, num_runs))
    return Transition(np.ascontiguousarray(x, dtype=float), output, reward, discount,
                      np.ascontiguousarray(x_next, dtype=float), rate, active)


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
