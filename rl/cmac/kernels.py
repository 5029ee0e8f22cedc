"""The CMAC's compiled loops (numba) and the address table they read; `rl.cmac` explains both.

The table holds, per partition t, the hash terms a_{t,i}·c_{t,i}(q) for every
quantized level q of every dimension i (`address_table`; `check_size` bounds
it); `_locate` picks x's column in each dimension and `_element` sums the picked
terms into h_t and maps it onto the M storage elements (`mapping`). The kernels
loop over runs and inputs with those two: addresses, predictions, the LMS step
(with the undo it needs), and the fused Q-learning step. Every kernel takes the
addressing arguments in one order, `CMAC._addressing`'s: lower, scale, top,
table, columns, mode, shift, storage.
"""

import numba
import numpy as np

_MAX_TABLE_BYTES = 1 << 28
_MAX_WEIGHT_BYTES = 1 << 32
_COLLISION_FREE, _SHIFT, _FASTRANGE = 0, 1, 2


def mapping(config):
    """How `_element` maps h_t onto the M elements: (mode, shift).

    Collision-free, h_t is the element; for M = 2^m (m ≤ 32) it is h_t's top m
    bits, h_t >> (64 − m); otherwise ⌊(h_t >> 32)·M / 2^32⌋, shifting by 32.
    """
    m = config.num_storage.bit_length() - 1
    if config.collision_free:
        mode = _COLLISION_FREE
    elif config.num_storage == 1 << m and 1 <= m <= 32:
        mode = _SHIFT
    else:
        mode = _FASTRANGE
    return mode, np.uint64(64 - m if mode == _SHIFT else 32)


def check_size(config, num_runs: int = 1, num_outputs=None) -> int:
    """Raises ValueError if a `CMAC` of these settings (`config` a `rl.cmac.CMACConfig`)
    would need address tables over 256 MiB or weights over 4 GiB; returns the number
    of hash sets it holds (H, the key sets `address_table` tabulates)."""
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


def _coordinates(config, dim):
    """c_{t,i}(q) for every quantized level q of dimension `dim`: int64 (P, Q_i)."""
    levels = np.arange(config.num_partitions * config.resolution[dim] + 1)
    return (levels + config.partition_offsets()[:, dim, None]) // config.num_partitions


def address_table(config, keys, k):
    """The address table T (P, columns), uint64, and column offsets (d, H, K), int64.

    Column columns[i, r, k] + q of T holds, for each partition t, the term
    a_{t,i}·c_{t,i}(q) of hash set r's and output k's hash, from keys a (H, K, P,
    d+1) (dimension 0's terms also hold a_{t,0}), so summing the d columns that
    x's levels pick gives h_t(c). Collision-free, the terms number the regions
    instead, shared by all runs and outputs, and `keys` is None.
    """
    coordinates = [_coordinates(config, i) for i in range(config.num_dims)]  # (P, Q_i)
    widths = [c.shape[1] for c in coordinates]
    if config.collision_free:
        sizes = [r + 1 for r in config.resolution]
        strides = np.cumprod([1] + sizes[:0:-1])[::-1]
        terms = [c * stride for c, stride in zip(coordinates, strides)]
        terms[0] = terms[0] + (np.arange(config.num_partitions) * int(np.prod(sizes)))[:, None]
        table = np.concatenate(terms, axis=1).astype(np.uint64)
        starts = np.cumsum([0] + widths[:-1])
        return table, np.broadcast_to(starts[:, None, None], (config.num_dims, 1, k)).copy()
    hashes = keys.shape[0]
    blocks = []
    for i, c in enumerate(coordinates):
        term = keys[..., i + 1, None] * c.astype(np.uint64)  # (H, K, P, Q_i)
        if i == 0:
            term += keys[..., 0, None]
        blocks.append(term.transpose(2, 0, 1, 3).reshape(config.num_partitions, -1))
    table = np.ascontiguousarray(np.concatenate(blocks, axis=1))
    starts = np.cumsum([0] + [hashes * k * w for w in widths[:-1]])
    columns = (starts[:, None, None]
               + np.arange(hashes * k).reshape(1, hashes, k) * np.asarray(widths)[:, None, None])
    return table, columns


@numba.njit(cache=True, inline="always")
def _locate(x, lower, scale, top, columns, r, k, column):
    """Fills column[i] with the table column of x's level q_i = ⌊P·u_i⌋ (clipped)."""
    for i in range(x.shape[0]):
        u = min(max((x[i] - lower[i]) * scale[i], 0.0), top[i])
        column[i] = columns[i, r, k] + np.int64(u)  # truncation is the floor: u >= 0


@numba.njit(cache=True, inline="always")
def _element(table, column, t, mode, shift, storage):
    """Partition t's element: h_t = Σ_i T[t, column_i], then ⌊(h_t >> 32)·M / 2^32⌋.

    For M = 2^m that is h_t >> (64 − m); collision-free, h_t is the region's number.
    """
    h = table[t, column[0]]
    for i in range(1, column.shape[0]):
        h += table[t, column[i]]
    if mode == _SHIFT:
        h >>= shift
    elif mode == _FASTRANGE:
        h = ((h >> shift) * storage) >> shift
    return np.int64(h)


@numba.njit(cache=True)
def address_kernel(x, runs, lower, scale, top, table, columns, mode, shift, storage, out):
    """out[n, k, t]: the element partition t of output k addresses for x[n] of run runs[n]."""
    column = np.empty(x.shape[1], np.int64)
    per_run = columns.shape[1] > 1
    for n in range(x.shape[0]):
        r = runs[n] if per_run else 0
        for k in range(out.shape[1]):
            _locate(x[n], lower, scale, top, columns, r, k, column)
            for t in range(out.shape[2]):
                out[n, k, t] = _element(table, column, t, mode, shift, storage)


@numba.njit(cache=True)
def predict_kernel(x, runs, lower, scale, top, table, columns, mode, shift, storage,
                    weights, base, out):
    """out[n, k]: the average of the P elements output k of run runs[n] addresses for x[n]."""
    column = np.empty(x.shape[1], np.int64)
    num_partitions = table.shape[0]
    inverse = 1.0 / num_partitions
    per_run = columns.shape[1] > 1
    for n in range(x.shape[0]):
        r = runs[n] if per_run else 0
        for k in range(out.shape[1]):
            _locate(x[n], lower, scale, top, columns, r, k, column)
            start = base[runs[n], k]
            total = 0.0
            for t in range(num_partitions):
                total += weights[start + _element(table, column, t, mode, shift, storage)]
            out[n, k] = total * inverse


@numba.njit(cache=True)
def lms_kernel(x, lower, scale, top, table, columns, mode, shift, storage, output,
                weights, base, target, rate, error, saved, limit):
    """`CMAC.update` on N samples of each of B runs, x (B·N, d) run by run: per run b,
    sample after sample, ε = target − prediction, then each addressed element += β_b ε.

    The elements are moved one partition after another, as `rl.cmac.lms.sparse_lms` does;
    their values before sample n are saved at saved[n·P:(n+1)·P]. If ε or a moved
    element leaves [−limit, limit], every sample so far is undone and the kernel
    returns the sample's index; otherwise −1.
    """
    num_dims = x.shape[1]
    num_samples = x.shape[0] // rate.shape[0]
    num_partitions = table.shape[0]
    column = np.empty(num_dims, np.int64)
    element = np.empty(num_partitions, np.int64)
    inverse = 1.0 / num_partitions
    per_run = columns.shape[1] > 1
    for n in range(x.shape[0]):
        b = n // num_samples
        k = output[n]
        _locate(x[n], lower, scale, top, columns, b if per_run else 0, k, column)
        start = base[b, k]
        total = 0.0
        for t in range(num_partitions):
            element[t] = start + _element(table, column, t, mode, shift, storage)
            value = weights[element[t]]
            saved[n * num_partitions + t] = value
            total += value
        e = target[n] - total * inverse
        error[n] = e
        step = rate[b] * e
        for t in range(num_partitions):
            weights[element[t]] += step
        bad = not np.isfinite(e)
        for t in range(num_partitions):
            bad |= not abs(weights[element[t]]) <= limit
        if bad:
            restore_kernel(x, lower, scale, top, table, columns, mode, shift, storage,
                            output, weights, base, saved, n + 1, rate.shape[0])
            return n
    return -1


@numba.njit(cache=True)
def restore_kernel(x, lower, scale, top, table, columns, mode, shift, storage, output,
                    weights, base, saved, count, num_runs):
    """Undoes samples count − 1, …, 0 of `lms_kernel`, last first, from `saved`."""
    num_samples = x.shape[0] // num_runs
    num_partitions = table.shape[0]
    column = np.empty(x.shape[1], np.int64)
    per_run = columns.shape[1] > 1
    for n in range(count - 1, -1, -1):
        b = n // num_samples
        k = output[n]
        _locate(x[n], lower, scale, top, columns, b if per_run else 0, k, column)
        start = base[b, k]
        for t in range(num_partitions - 1, -1, -1):
            weights[start + _element(table, column, t, mode, shift, storage)] = \
                saved[n * num_partitions + t]


@numba.njit(cache=True, inline="always")
def _value(x, lower, scale, top, table, columns, r, k, column, mode, shift, storage,
           weights, start):
    """CMAC_k(x) of one run: the average of the P elements from `start` that x addresses."""
    _locate(x, lower, scale, top, columns, r, k, column)
    total = 0.0
    for t in range(table.shape[0]):
        total += weights[start + _element(table, column, t, mode, shift, storage)]
    return total * (1.0 / table.shape[0])


@numba.njit(cache=True)
def td_kernel(x, x_next, lower, scale, top, table, columns, mode, shift, storage, upper,
               weights, base, output, reward, discount, rate, active, traces, decay,
               error, q_next, clipped):
    """`CMAC.td_update`: per active run, q' at x', δ, the step on output k at x, q' again."""
    num_dims = x.shape[1]
    num_outputs = q_next.shape[1]
    num_partitions = table.shape[0]
    column = np.empty(num_dims, np.int64)
    element = np.empty(num_partitions, np.int64)
    inverse = 1.0 / num_partitions
    per_run = columns.shape[1] > 1
    span = weights.shape[0] // x.shape[0]  # K·M elements per run
    for b in range(x.shape[0]):
        if not active[b]:
            continue
        r = b if per_run else 0
        outside = False
        for i in range(num_dims):
            if x_next[b, i] < lower[i] or x_next[b, i] > upper[i]:
                outside = True
        clipped[b] = outside
        best = -np.inf
        for k in range(num_outputs):
            v = _value(x_next[b], lower, scale, top, table, columns, r, k, column, mode, shift,
                       storage, weights, base[b, k])
            if v > best:
                best = v
        k = output[b]
        _locate(x[b], lower, scale, top, columns, r, k, column)
        start = base[b, k]
        total = 0.0
        for t in range(num_partitions):
            element[t] = start + _element(table, column, t, mode, shift, storage)
            total += weights[element[t]]
        delta = reward[b] + discount[b] * best - total * inverse
        error[b] = delta
        step = rate[b] * delta
        if traces.shape[0] > 0:
            first = b * span
            for m in range(first, first + span):
                traces[m] *= decay[b]
            for t in range(num_partitions):
                traces[element[t]] += 1.0
            for m in range(first, first + span):
                weights[m] += step * traces[m]
        else:
            for t in range(num_partitions):
                weights[element[t]] += step
        for k in range(num_outputs):
            q_next[b, k] = _value(x_next[b], lower, scale, top, table, columns, r, k, column,
                                  mode, shift, storage, weights, base[b, k])
