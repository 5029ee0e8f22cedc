"""CMAC predict-plus-update queries per second against a tiles3-style Python tile coder.

Work: one LMS step per query (address x, average the addressed elements, move
them by β ε), 8 partitions, 3-D input, 64 storage elements, B = 1024 runs.
Peer: the same step written per sample in the style of Sutton's `tiles3` (its
`tiles` function with an integer table size, Python's tuple hash, lists of
weights), one weight list per run, same partitions, offsets and storage.
Ours: `rl.cmac.CMAC.update` on all runs at once (one compiled pass). Beside it,
the same step in numpy array operations alone, on the CMAC's own address
tables (checked to give the same weights), to show what the compiled kernel earns.
"""

from math import floor

import numpy as np

from benchmarks.common import Comparison, rate
from rl.cmac import CMAC, CMACConfig

NUM_RUNS = 1024
NUM_PARTITIONS = 8
NUM_STORAGE = 64
RESOLUTION = 10
LEARNING_RATE = 0.1


def tiles(size, numtilings, floats):
    """tiles3's `tiles` with an integer table size: one hashed tile per tiling."""
    qfloats = [floor(f * numtilings) for f in floats]
    result = []
    for tiling in range(numtilings):
        tiling_x2 = tiling * 2
        coords = [tiling]
        b = tiling
        for q in qfloats:
            coords.append((q + b) // numtilings)
            b += tiling_x2
        result.append(hash(tuple(coords)) % size)
    return result


def _peer_step(weights, inputs, targets):
    scale = RESOLUTION  # the box is the unit cube, so a tile is 1/RESOLUTION wide
    for w, x, y in zip(weights, inputs, targets):
        active = tiles(NUM_STORAGE, NUM_PARTITIONS, [v * scale for v in x])
        estimate = sum(w[i] for i in active) / NUM_PARTITIONS
        step = LEARNING_RATE * (y - estimate)
        for i in active:
            w[i] += step


def _numpy_step(cmac):
    """`cmac.update` for shared hashing and M = 2^m, in numpy array operations.

    Levels q (d, B); each partition's hash is the sum of d columns of the CMAC's
    `address_table`; the top m bits pick the element; gather, average, and one scatter
    per partition (runs never share an element, so a partition's scatter has no repeats).
    """
    addresses = cmac.address_table
    lower, scale, top = (v[:, None] for v in (addresses.lower, addresses.scale, addresses.top))
    table, columns = addresses.table, addresses.columns[:, 0, 0]
    shift = addresses.shift
    base = addresses.base[:, 0]
    flat = cmac.weights.reshape(-1)
    if not np.shares_memory(flat, cmac.weights):
        raise AssertionError("the numpy step must write the CMAC's own weights")

    def step(x, y):
        u = np.array(x.T, dtype=float)
        u -= lower
        u *= scale
        np.maximum(u, 0.0, out=u)
        np.minimum(u, top, out=u)
        q = u.astype(np.int64)
        h = table.take(q[0] + columns[0], axis=1)
        for i in range(1, q.shape[0]):
            h += table.take(q[i] + columns[i], axis=1)
        h >>= shift
        elements = h.view(np.int64)
        elements += base
        error = y - flat.take(elements).sum(axis=0) * (1.0 / NUM_PARTITIONS)
        change = LEARNING_RATE * error
        for partition in elements:
            flat[partition] += change
    return step


def _batches(count):
    rng = np.random.default_rng(0)
    inputs = rng.random((count, NUM_RUNS, 3))
    targets = np.sin(3 * inputs).sum(axis=-1)
    return inputs, targets


def _cycle(count, step):
    state = {"next": 0}

    def call():
        step(state["next"] % count)
        state["next"] += 1
    return call


def compare(quick):
    config = CMACConfig(lower=(0.0,) * 3, upper=(1.0,) * 3, resolution=RESOLUTION,
                        num_partitions=NUM_PARTITIONS, num_storage=NUM_STORAGE)
    count = 8
    inputs, targets = _batches(count)
    seconds = 0.3 if quick else 1.0

    cmac = CMAC(config, NUM_RUNS)
    cmac.update(inputs[0], targets[0], LEARNING_RATE)  # compile outside the timing
    ours = rate(_cycle(count, lambda i: cmac.update(inputs[i], targets[i], LEARNING_RATE)),
                work=NUM_RUNS, min_seconds=seconds)

    arrays = CMAC(config, NUM_RUNS)
    numpy_step = _numpy_step(arrays)
    check = CMAC(config, NUM_RUNS)
    for i in range(count):
        check.update(inputs[i], targets[i], LEARNING_RATE)
        numpy_step(inputs[i], targets[i])
    if not np.array_equal(check.weights, arrays.weights):
        raise AssertionError("the numpy step does not do the CMAC's update")
    numpy_rate = rate(_cycle(count, lambda i: numpy_step(inputs[i], targets[i])),
                      work=NUM_RUNS, min_seconds=seconds)

    weights = [[0.0] * NUM_STORAGE for _ in range(NUM_RUNS)]
    python_inputs, python_targets = inputs.tolist(), targets.tolist()
    peer = rate(_cycle(count, lambda i: _peer_step(weights, python_inputs[i], python_targets[i])),
                work=NUM_RUNS, min_seconds=seconds, repeats=2 if quick else 3)

    shape = f"P={NUM_PARTITIONS}, d=3, M={NUM_STORAGE}, B={NUM_RUNS}"
    return [
        Comparison(f"CMAC predict+update queries/s, {shape} vs tiles3-style Python",
                   ours, peer, "queries/s", 50.0),
        Comparison("  same step in numpy array operations (no compiled kernel)",
                   numpy_rate, peer, "queries/s", 50.0),
    ]
