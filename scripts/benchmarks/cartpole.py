"""Cart-pole control steps per second: our tasks and batched simulator against peers.

(a) peer: `dm_control.suite.load("cartpole", "balance", environment_kwargs=
    {"control_timestep": 0.02})`, `env.step` with uniform random actions.
(b) ours: `tasks.load("cartpole", "balance")`, `env.step` with random bang-bang
    actions; episodes end and reset as they would in training.
(c) `tasks.cartpole_batch.CartPoleBatch` at B = 64 and 256 on 2 threads, every
    member's step counted.
(d) the physical limit: `mujoco.mj_step` on our model, the same substeps per
    control step, in a tight loop on one thread; (c) is set against 2 x (d).

Each is timed once per round, for three rounds, and keeps its best.
"""


import mujoco
import numpy as np
from dm_control import suite

import tasks
from benchmarks.common import Comparison, interleaved_rates, stepper
from tasks.cartpole import get_model_and_assets
from tasks.cartpole_batch import CartPoleBatch

NTHREAD = 2
BATCH_SIZES = (64, 256)
RAW_TARGETS = {64: 0.6, 256: 0.8}   # fraction of NTHREAD x raw mj_step
ENV_STEP_TARGET = 2.5               # (b) against (a): our task's own cost is small


def _stepper(env, actions):
    env.reset()
    return stepper(env.step, actions)


def compare(quick):
    rng = np.random.default_rng(0)
    peer_env = suite.load("cartpole", "balance",
                          environment_kwargs={"control_timestep": 0.02})
    ours_env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})
    model = mujoco.MjModel.from_xml_string(*get_model_and_assets())
    data = mujoco.MjData(model)
    data.ctrl[0] = 20.0
    n_sub_steps = round(ours_env.control_timestep() / model.opt.timestep)

    # name -> (the work of one call, the call)
    candidates = {
        "peer": (1, _stepper(peer_env, rng.uniform(-1, 1, (1000, 1)))),
        "ours": (1, _stepper(ours_env, rng.integers(0, 3, 1000))),
        "raw": (1, lambda: mujoco.mj_step(model, data, n_sub_steps)),
    }
    for batch_size in BATCH_SIZES:
        sim = CartPoleBatch("balance", batch_size, random=0, nthread=NTHREAD)
        candidates[batch_size] = (batch_size,
                                  _stepper(sim, rng.integers(0, 3, (100, batch_size))))

    rates = interleaved_rates(candidates, min_seconds=0.2 if quick else 0.5)

    peer = rates["peer"]
    rows = [Comparison("cartpole env.step vs dm_control suite cartpole",
                       rates["ours"], peer, "steps/s", ENV_STEP_TARGET)]
    rows += [Comparison(f"cartpole batched B={b}, {NTHREAD} threads vs suite env.step",
                        rates[b], peer, "steps/s", 10.0) for b in BATCH_SIZES]
    rows += [Comparison(f"cartpole batched B={b}, {NTHREAD} threads vs {NTHREAD} x raw mj_step",
                        rates[b], NTHREAD * rates["raw"], "steps/s", RAW_TARGETS[b])
             for b in BATCH_SIZES]
    return rows
