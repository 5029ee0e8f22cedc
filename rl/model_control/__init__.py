"""The explicit-model approach (section 3) on the cart-pole: fit a model, control it optimally.

    learner = ModelControl(ModelControlConfig(), seeds=range(16))
    for record in learner.train():      # one rl.svic.TrialRecord per trial and seed
        write_row(record.as_dict())
    learner.summary()                   # failures before balancing, per seed

Each seed fits, per action k, the affine model x' ≈ x + [x, 1] · W_k of its own real
transitions (ridge-regularised least squares from running sums), takes the linear model
x' = A x + B u + c the fits give (u the force over F), solves the discrete Riccati
equation for the cost Σ xᵀQx + R u² and acts on it: the action nearest the LQR force
(`controller="lqr"`), or an exhaustive lookahead over the per-action fits with the LQR
value xᵀPx as terminal cost (`"lookahead"`). Before that it pushes at random until each
action has `warmup_transitions` transitions; there is no other exploration.

The modules, in reading order:
  rules       the fit, the linear model, the Riccati solution and the controllers as
              pure functions of arrays;
  config      `ModelControlConfig`;
  learner     `ModelControl`, which holds the arrays of B seeds and steps them in
              lockstep on a `tasks.cartpole_batch.CartPoleBatch`;
  checkpoint  `ModelControl.save` / `ModelControl.load` as an `rl.common.io` bundle (no pickle).

Seed s takes its simulator member's seed and its exploration stream from
`rl.svic.seed_streams(s)`, as SVIC's and ASE/ACE's seed s do (the same initial
angles), so its trials are bit-identical in any batch.
"""

from rl.model_control.config import CONTROLLERS, ModelControlConfig
from rl.model_control.learner import ModelControl
from rl.model_control.rules import (fit_affine, linear_model, lookahead_actions,
                                    lookahead_costs, lqr_actions, lqr_gain, predict,
                                    solve_dare, transition_sums)

__all__ = ["CONTROLLERS", "ModelControl", "ModelControlConfig", "fit_affine", "linear_model",
           "lookahead_actions", "lookahead_costs", "lqr_actions", "lqr_gain", "predict",
           "solve_dare", "transition_sums"]
