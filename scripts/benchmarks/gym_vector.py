"""Sub-environment steps per second of `gymnasium.make_vec` on our cart-pole ids.

(a) ours: `gymnasium.make_vec("tasks/CartPoleBalance-v0", num_envs=n)`, the
    vector entry point `tasks.gym_vector.CartPoleVectorEnv` (one thread), at
    n = 64 and 256, random actions, next-step autoreset as episodes end.
(b) peer figure, no target: `SyncVectorEnv` over n of our single envs
    (`vectorization_mode="sync"`), the same actions: what `make_vec` gave before the
    vector entry point. Its ratio is bounded by (f) / (b), the physics' own rate
    against it, so a fixed multiple of it is no goal: (a)'s goal is set against (f).
(c) peer: `AsyncVectorEnv` over 2 workers (one sub-environment each, one per core).
(d) peer: `tasks.cartpole_batch.CartPoleBatch.step` at n, one thread: the
    simulator underneath, so (a) / (d) is what the wrapper keeps.
(e) orientation only, no target: Gymnasium's own `CartPoleVectorEnv`
    (`CartPole-v1`), numpy's explicit Euler on a frictionless cart-pole: other
    physics, so its ratio is no goal.
(f) the physics bound: `mujoco.batch.Batch` of the cart-pole's model stepped at n, one
    thread (MuJoCo's own C loop over the model's 0.02 s RK4 step, no task logic). A
    vector env on one thread steps every sub-environment's physics in full, so it cannot
    pass (f): (a) against (f) has the target 0.9, the wrapper and the task's logic
    costing at most a tenth; (f) against (b) is shown as the bound of (a) / (b), no
    target. (a) with `nthread=2` is timed as well, against (b), no target.
Each is timed once per round, for three rounds, and keeps its best.
"""

import gymnasium
import mujoco
import mujoco.batch
import numpy as np

import tasks
from benchmarks.common import Comparison, env_rates, stepper
from tasks import cartpole
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import CartPoleBatch

ENV_ID = tasks.gym.IDS["cartpole", "balance"]
NUM_ENVS = (64, 256)
ASYNC_WORKERS = 2
TARGETS = {"physics": 0.9, "async": 8.0, "batch": 0.8}


def _physics(n, actions):
    """`mujoco.batch.Batch.step` of n cart-poles, the forces of the next row of `actions`
    each time, as a call: the physics of n env steps and nothing else."""
    batch = mujoco.batch.Batch(cartpole.compiled_model(), n, 1)
    batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
    ctrl = batch.bind("ctrl")
    forces = logic.forces(actions, logic.FORCE, actions.shape)

    def step(row):
        ctrl[:, 0] = row
        batch.step()
    return stepper(step, forces)


def compare(quick):
    rng = np.random.default_rng(0)
    candidates, envs = {}, []
    for n in NUM_ENVS:
        actions = rng.integers(0, 3, (100, n))
        for name, mode, kwargs in (("ours", "vector_entry_point", {}),
                                   ("ours2", "vector_entry_point", {"nthread": 2}),
                                   ("sync", "sync", {})):
            env = gymnasium.make_vec(ENV_ID, num_envs=n, vectorization_mode=mode, **kwargs)
            env.reset(seed=0)
            envs.append(env)
            candidates[name, n] = (n, stepper(env.step, actions))
        batch = CartPoleBatch("balance", n, random=0)
        batch.reset()
        candidates["batch", n] = (n, stepper(batch.step, actions))
        candidates["physics", n] = (n, _physics(n, actions))
        gym_env = gymnasium.make_vec("CartPole-v1", num_envs=n,
                                     vectorization_mode="vector_entry_point")
        gym_env.reset(seed=0)
        envs.append(gym_env)
        candidates["gymnasium", n] = (n, stepper(gym_env.step, actions % 2))
    async_env = gymnasium.make_vec(ENV_ID, num_envs=ASYNC_WORKERS, vectorization_mode="async")
    async_env.reset(seed=0)
    envs.append(async_env)
    candidates["async"] = (ASYNC_WORKERS, stepper(
        async_env.step, rng.integers(0, 3, (100, ASYNC_WORKERS))))
    rates = env_rates(candidates, envs, quick)

    rows = []
    for n in NUM_ENVS:
        ours = rates["ours", n]
        rows += [
            Comparison(f"gym make_vec n={n} vs mujoco.batch physics of the same model, "
                       "one thread (the physics bound)", ours, rates["physics", n],
                       "env steps/s", TARGETS["physics"]),
            Comparison(f"gym make_vec n={n} vs SyncVectorEnv of our envs (peer figure, "
                       "no target)", ours, rates["sync", n], "env steps/s", None),
            Comparison(f"gym make_vec n={n}, nthread=2, vs SyncVectorEnv of our envs "
                       "(peer figure, no target)", rates["ours2", n], rates["sync", n],
                       "env steps/s", None),
            Comparison(f"mujoco.batch physics n={n} vs SyncVectorEnv (the sync rows' "
                       "bound on one thread, no target)", rates["physics", n],
                       rates["sync", n], "env steps/s", None),
            Comparison(f"gym make_vec n={n} vs AsyncVectorEnv, {ASYNC_WORKERS} workers", ours,
                       rates["async"], "env steps/s", TARGETS["async"]),
            Comparison(f"gym make_vec n={n} vs CartPoleBatch.step (overhead)", ours,
                       rates["batch", n], "env steps/s", TARGETS["batch"]),
            Comparison(f"gym make_vec n={n} vs gymnasium CartPole-v1 vector "
                       "(orientation: other physics, no target)", ours,
                       rates["gymnasium", n], "env steps/s", None),
        ]
    return rows
