"""SVIC (Figure 1-3): stochastic value iteration with one CMAC per action, batched over seeds.

    learner = SVIC(SVICConfig(), seeds=range(16))
    for record in learner.train():          # one TrialRecord per trial and seed
        write_row(record.as_dict())
    learner.summary()                       # failures before balancing, per seed
    policy = learner.policy(0)              # greedy η of seed 0: observation -> action

Actions are the cart-pole's: 0 impulse left (+F), 1 impulse right (−F), 2 no
impulse; x = (θ, θ̇, ẋ) (and the cart position x with `include_cart_position`).
Inputs outside a CMAC's box are clipped to its edge, so the outermost regions
reach to infinity; `SVIC.clipped` counts them.

The modules, in reading order:
  rules       the update rule as pure functions of arrays (`svic_td_error`, as
              rlax's `q_learning`; `select_actions`, and SVI's `n_step_return` and
              ξ_t from `rl.tabular.rules`), the on-policy targets (`sarsa_td_error`,
              `expected_sarsa_td_error` under `policy_probabilities`, π of the
              ξ-greedy choice; `td_target` of `SVICConfig.target`), the traces
              (`trace_step`, accumulating or replacing, and `trace_update`), the
              cart-pole's mirror symmetry (`fold`, `unfold_actions`) and θ's regions
              between given edges (`warp_angle`);
  config      `SVICConfig`, the chapter's settings as defaults, each group of
              fields documented and checked beside the code it configures;
  approximator  the CMACs one per action and their inputs (`cmac_inputs`);
  presets     named tuned settings per task and judgement, with their provenance
              (`SVICConfig.preset(name)`, files in rl/svic/presets/);
  learner     `SVIC`, which holds the arrays and advances B learners in lockstep
              on a `tasks.cartpole_batch.CartPoleBatch` (or, with
              `backend="environments"`, on one `tasks.load("cartpole", ...)`
              environment per seed, `tasks.environment_batch`);
  update      `CMACUpdate`, the one-step update toward the target that every
              option shares;
  trials      each seed's phase, counters and trial records (`Trials`);
  judgement   judgement (b)'s greedy trials side by side (`GreedyJudgement`);
  memory      the options that remember: replay, Dyna's model, n-step queues;
  streams     each seed's random streams (`seed_streams`);
  records     `TrialRecord`, `summarize`, `LiveState`;
  policy      `GreedyPolicy`, and `cmac_weights` of a learner's CMACs;
  checkpoint  `SVIC.save` / `SVIC.load` as an `rl.common.io` bundle (no pickle).

Each seed has its own simulator members and its own exploration stream, so its
trials are bit-identical on either backend and in any batch. Trials of finished
members are frozen and cost no physics time.

Balance is judged two ways, both recorded: (a) the chapter's, the learning
trial itself lasts the whole time limit (600 s); (b) greedy, after each
learning trial a trial with exploration and learning off, on separate
simulator members, lasts it (`SVICConfig.greedy_trials`).
"""

from rl.svic.config import NUM_ACTIONS, SVICConfig
from rl.svic.learner import BACKENDS, SVIC
from rl.svic.approximator import MULTIRESOLUTION, cmac_inputs
from rl.svic.policy import GreedyPolicy, cmac_weights, set_cmac_weights
from rl.svic.records import LiveState, TrialRecord, summarize
from rl.svic.rules import (DECAY_UNITS, TARGETS, expected_sarsa_td_error, fold,
                           greedy_probability, n_step_return, policy_probabilities,
                           sarsa_td_error, select_actions, svic_td_error, td_target, trace_step,
                           trace_update, unfold_actions, warp_angle)
from rl.svic.streams import seed_streams

__all__ = ["BACKENDS", "DECAY_UNITS", "MULTIRESOLUTION", "NUM_ACTIONS", "SVIC", "TARGETS",
           "GreedyPolicy", "LiveState", "SVICConfig", "TrialRecord", "cmac_inputs", "cmac_weights",
           "expected_sarsa_td_error", "fold", "greedy_probability", "n_step_return",
           "policy_probabilities", "sarsa_td_error", "seed_streams", "select_actions",
           "set_cmac_weights", "summarize", "svic_td_error", "td_target", "trace_step",
           "trace_update", "unfold_actions", "warp_angle"]
