"""Greedy policies η judged from starts they never trained on, batched: how often each
lasts the time limit.

    result = evaluate(config, seeds, weights, starts=100, time_limit=120.0)
    result.share        # (P,): each policy's share of its starts that lasted 120 s
    result.seconds      # (P, N): how long it lasted from each start

Policy p is `weights[..., p, :, :]` (laid out as `rl.svic.cmac_weights` reads a
learner's, `rl.svic.policy_files.PolicySet`'s too: `evaluate(*policy_set)`), the policy of seed
`seeds[p]`. It runs from N starts of that seed: start j is the first episode of a
cart-pole seeded by `unseen_start_seeds(seed, N)[j]`, the first word of
`numpy.random.SeedSequence(seed, spawn_key=(100 + j,))`. Training seeds its members
with spawn keys 0-3 of the same seed (`rl.svic.seed_streams`), so these starts are
none it learned or was judged on, and the policies of one seed (a run's kept and
final ones, say) run from the same starts; `start_seeds` gives others.

All P·N runs step together on one `CartPoleBatch` (member p·N + j), each acting
greedily, argmax_k CMAC_{p,k}(x) (the lowest action on ties), until it fails or lasts
the time limit: the CMACs predict the (P, N) batch at once, a policy per run. Member
p·N + j is `tasks.load("cartpole", task, {"random": its start seed})` run by policy
p's `GreedyPolicy`, step for step.
"""

import typing

import numpy as np

from rl.common.seeds import parse_seeds
from rl.svic.policy_files import weights_shape
from rl.svic import SVICConfig, cmac_inputs, set_cmac_weights, unfold_actions
from tasks.cartpole_batch import CartPoleBatch
from tasks.cartpole_logic import CONTROL_TIMESTEP
from tasks.checks import check_count, check_real_array, positive_number

START_KEY = 100     # start j of a seed is its SeedSequence's child of spawn key START_KEY + j
TARGET_SHARE = 0.95     # the share of unseen starts a kept controller should last from


class Evaluation(typing.NamedTuple):
    """What P policies did from N starts each.

    Attributes:
      seeds: the seed of each policy, (P,).
      start_seeds: int64 (P, N), each start's member seed.
      steps: int64 (P, N), the 0.02 s steps each run lasted.
      balanced: bool (P, N), whether it lasted the time limit.
      time_limit: s.
    """

    seeds: tuple
    start_seeds: np.ndarray
    steps: np.ndarray
    balanced: np.ndarray
    time_limit: float

    @property
    def seconds(self):
        """Survival times [s], float64 (P, N)."""
        return self.steps * CONTROL_TIMESTEP

    @property
    def share(self):
        """Each policy's share of starts that lasted the time limit, float64 (P,)."""
        return self.balanced.mean(axis=1)


def unseen_start_seeds(seed, count):
    """The member seeds of seed `seed`'s first `count` evaluation starts (spawn keys
    START_KEY + j of `SeedSequence(seed)`), ints."""
    seed = check_count("seed", seed, 0)
    count = check_count("count", count)
    return [int(np.random.SeedSequence(seed, spawn_key=(START_KEY + j,)).generate_state(1)[0])
            for j in range(count)]


def evaluate(config, seeds, weights, starts=100, time_limit=None, start_seeds=None, nthread=1,
             progress=None):
    """Runs P greedy policies from N starts each; returns an `Evaluation`.

    Args:
      config: the policies' `SVICConfig` (their CMACs' layout and the task).
      seeds: the seed of each policy, P integers >= 0 (repeats allowed: policies of
        one seed run from the same starts).
      weights: the policies' CMAC weights, `rl.svic.cmac_weights`' shape over P runs.
      starts: N, the starts per policy (`unseen_start_seeds`).
      time_limit: s a run must last (default: config.time_limit), finite.
      start_seeds: None, or int (P, N) member seeds to start from instead.
      nthread: the batch's physics threads (results do not depend on it).
      progress: None, or called after each control step of the batch with the runs
        it stepped (P·N at first, fewer as runs end).

    Raises:
      TypeError, ValueError: naming the argument that does not fit.
    """
    if not isinstance(config, SVICConfig):
        raise TypeError(f"config must be an SVICConfig, got {type(config).__name__}")
    seeds = parse_seeds(seeds, distinct=False)
    count = len(seeds)
    weights = check_real_array("weights", weights)
    shape = weights_shape(config, count)
    if weights.shape != shape:
        raise ValueError(f"weights must have shape {shape} ({count} policies), "
                         f"got {weights.shape}")
    if not np.isfinite(weights).all():
        raise ValueError("weights must be finite")
    time_limit = positive_number("time_limit",
                                 config.time_limit if time_limit is None else time_limit)
    if start_seeds is None:
        start_seeds = np.array([unseen_start_seeds(s, check_count("starts", starts))
                                for s in seeds], np.int64)
    else:
        start_seeds = _check_start_seeds(start_seeds, count)
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be None or callable, got {progress!r}")
    sim = CartPoleBatch(config.task, start_seeds.size, random=start_seeds.ravel().tolist(),
                        integrator=config.integrator, nthread=nthread,
                        **{**config.task_kwargs(), "time_limit": time_limit})
    cmac = config.approximator(count)
    set_cmac_weights(cmac, weights)

    def greedy(observation):
        x, flipped = cmac_inputs(config, observation)
        actions = np.argmax(cmac.predict(x.reshape(*start_seeds.shape, -1)), axis=-1)
        return unfold_actions(actions.reshape(-1), flipped)

    steps, balanced = run_from_starts(sim, greedy, progress)
    return Evaluation(seeds, start_seeds, steps.reshape(start_seeds.shape),
                      balanced.reshape(start_seeds.shape), time_limit)


def run_from_starts(sim, act, progress=None):
    """Runs every member of the `CartPoleBatch` `sim` from its first episode (a reset) with
    `act(observation) -> actions` (the batch's observation; one action per member) until
    it fails or lasts the batch's time limit.

    Returns:
      (steps, balanced): int64 and bool (members,), the 0.02 s steps each lasted and
      whether it lasted the time limit.
    """
    steps = np.zeros(sim.batch_size, np.int64)
    balanced = np.zeros(sim.batch_size, bool)
    running = np.ones(sim.batch_size, bool)
    timestep = sim.reset()
    while running.any():
        timestep = sim.step(act(timestep.observation))
        stepped = int(running.sum())
        ended = running & timestep.last()
        if ended.any():
            steps[ended] = timestep.steps[ended]
            balanced[ended] = timestep.truncated[ended]
            running &= ~ended
            sim.freeze(np.flatnonzero(ended))
        if progress is not None:
            progress(stepped)
    return steps, balanced


def _check_start_seeds(start_seeds, count):
    array = np.asarray(start_seeds)
    if array.dtype.kind not in "iu":
        raise TypeError(f"start_seeds must be integer seeds, got dtype {array.dtype}")
    if array.ndim != 2 or array.shape[0] != count or array.shape[1] < 1:
        raise ValueError(f"start_seeds must have shape ({count}, N >= 1), one row per policy, "
                         f"got {array.shape}")
    if (array < 0).any() or (array >= 2**32).any():
        raise ValueError("start_seeds must lie in [0, 2**32)")
    return array.astype(np.int64)
