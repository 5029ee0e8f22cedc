"""Pinned CMAC results: addresses, predictions, weights and errors after seeded updates and
TD steps, by sha256, for every addressing mode; and a saved CMAC that must stay readable.

A change of quantization, offsets, hashing, the LMS or TD step, or the file format shows
here. Digests are of float64/int64 arrays' bytes (C order, little-endian machines)."""

import hashlib
import pathlib

import numpy as np
import pytest

from rl.cmac import CMAC, CMACConfig

DATA = pathlib.Path(__file__).resolve().parents[2] / "data"

BOX = dict(lower=(-1.0, 0.0, 2.0), upper=(1.0, 5.0, 3.0), resolution=(4, 6, 3))
LAYOUTS = {
    "shift": CMACConfig(**BOX, num_storage=1024),
    "fastrange": CMACConfig(**BOX, num_storage=999, hash_seed=5),
    "per run, uniform": CMACConfig(**BOX, num_storage=512, hash_per_run=True, offsets="uniform"),
    "collision-free": CMACConfig(**BOX, num_partitions=4, num_storage=4 * 5 * 7 * 4),
}


def digest(*arrays):
    h = hashlib.sha256()
    for array in arrays:
        h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()[:16]


def inputs(config, shape, rng, margin=0.25):
    lower, upper = np.asarray(config.lower), np.asarray(config.upper)
    span = upper - lower
    return rng.uniform(lower - margin * span, upper + margin * span, shape + (config.num_dims,))


def lms_run(config, outputs):
    """Seeded single and N-sample updates, then predictions on fresh inputs."""
    rng = np.random.default_rng(11)
    cmac = CMAC(config, num_runs=3, num_outputs=outputs, initial_value=0.25)
    pick = (lambda shape: rng.integers(0, outputs, shape)) if outputs else (lambda shape: None)
    errors = []
    for _ in range(5):
        errors.append(cmac.update(inputs(config, (3,), rng), rng.normal(size=3),
                                  np.array([0.1, 0.5, 1.0]), output=pick((3,))))
    errors.append(cmac.update(inputs(config, (3, 40), rng), rng.normal(size=(3, 40)), 0.3,
                              output=pick((3, 40))))
    grid = inputs(config, (3, 50), rng)
    return (digest(cmac.addresses(grid)), digest(cmac.predict(grid)),
            digest(cmac.weights), digest(*errors), digest(cmac.collisions()))


def td_run(config, traced):
    """Seeded Q-learning steps (`CMAC.td_update`), with or without Watkins' traces."""
    rng = np.random.default_rng(23)
    cmac = CMAC(config, num_runs=4, num_outputs=3, initial_value=-0.5)
    traces = np.zeros(cmac.weights.shape) if traced else None
    x = inputs(config, (4,), rng)
    results = []
    for step in range(12):
        x_next = inputs(config, (4,), rng)
        output, reward = rng.integers(0, 3, 4), rng.normal(size=4)
        discount = rng.uniform(0.5, 1.0, 4) * (step % 5 != 4)  # every fifth step a failure
        error, q_next, clipped = cmac.td_update(
            x, output, reward, discount, x_next,
            np.array([0.05, 0.1, 0.5, 1.0]), active=np.array([True, True, step % 3 > 0, True]),
            traces=traces, trace_decay=rng.uniform(0, 0.9, 4) if traced else None)
        results += [error, q_next, clipped]
        x = x_next
    return digest(cmac.weights), digest(*results), digest(traces if traced else np.empty(0))


# (addresses, predictions, weights, errors, collisions) of `lms_run`.
LMS_PINS = {
    ("shift", None): ("e9f1fe185f84556b", "ec65b874e34eae08", "46ee8eaff9fd4c6e",
                      "3eff461c0035e649", "06ed03906f9519f6"),
    ("shift", 3): ("98a6e7b98e63de20", "b73847928e3f5898", "ea5a948a27e0ebe5",
                   "7ca5a3d6aafa42e1", "6fc66a54e5beb8a6"),
    ("fastrange", None): ("e6cf62146977c0ca", "371067ed0f520dd4", "e166a65d55f73853",
                          "0e9216a9eb47dda2", "8b323b2f87578ffd"),
    ("fastrange", 2): ("00f7ee2d316c4ffd", "2220f87894385769", "dc2be08c4e23e72d",
                       "c4c76cce2e6ca053", "8c0d61f430346cad"),
    ("per run, uniform", None): ("d4e37bea9b75e003", "50550bdb24b6f8c0", "a17bb2798e70a052",
                                 "ad67dc5ffef59560", "e257ed63d55e6e04"),
    ("per run, uniform", 3): ("596c466a999c2026", "3325caf1e29a42d8", "541952b35b1c7ffb",
                              "6d2f65981007c597", "da62e6a36892e501"),
    ("collision-free", None): ("e825295584b5a834", "8375d81f0db37d93", "e30aa9b66aab48b7",
                               "21c336b79c82d0e5", "9d908ecfb6b256de"),
    ("collision-free", 2): ("f459dbfdacb485ab", "b336bbfa5661e911", "1b845ded599a64a9",
                            "bf710976a076dd9c", "17b0761f87b081d5"),
}

# (weights, (error, q_next, clipped) of every step, traces) of `td_run`.
TD_PINS = {
    ("shift", False): ("8d3401055d80f7c8", "45787478981182c9", "e3b0c44298fc1c14"),
    ("shift", True): ("a3b2d37608941511", "1ff6c5454c11f5ba", "d8a16f26514893d9"),
    ("fastrange", True): ("8c4a837efb1d49e6", "ca139e9140e0ab5d", "fa58131097530b66"),
    ("per run, uniform", True): ("8f441479f4a3c054", "035fc8d2bca69700", "f791f7233c9bdd6b"),
    ("collision-free", False): ("44bf33fc399463e1", "90322d7f6b3c6569", "e3b0c44298fc1c14"),
    ("collision-free", True): ("28987c2be83805c1", "00e3911bc5ee3193", "656d6cab83d31e28"),
}


@pytest.mark.parametrize("layout, outputs", LMS_PINS)
def test_lms_results_are_pinned(layout, outputs):
    assert lms_run(LAYOUTS[layout], outputs) == LMS_PINS[layout, outputs]


@pytest.mark.parametrize("layout, traced", TD_PINS)
def test_td_results_are_pinned(layout, traced):
    assert td_run(LAYOUTS[layout], traced) == TD_PINS[layout, traced]


def test_a_saved_cmac_stays_readable():
    cmac = CMAC.load(DATA / "cmac_pinned")
    assert cmac.config == LAYOUTS["per run, uniform"]
    assert (cmac.num_runs, cmac.num_outputs) == (2, 3)
    assert digest(cmac.weights) == SAVED_WEIGHTS
    x = inputs(cmac.config, (2, 20), np.random.default_rng(4))
    assert digest(cmac.predict(x)) == SAVED_PREDICTIONS


SAVED_WEIGHTS = "a705c5d7d33b4298"
SAVED_PREDICTIONS = "889da1a01d57925c"
