"""SVIC's rule (Figure 1-3) as pure functions of arrays, in the manner of rlax's `q_learning`.

    do forever
      with probability ξ take k = argmax_i CMAC_i(x), else k uniform over the actions
      <x', r> = Simulate(x, k)
      w_k += β [r + γ max_i CMAC_i(x') − CMAC_k(x)] φ_k(x)
      x = x'

`select_actions` is the first line, `svic_td_error` the bracket of the third,
`greedy_probability` the ξ_t of a decaying exploration and `n_step_return`
Section 4's n-step target (SVI's own, from `rl.tabular.rules`: SVIC is stochastic
value iteration with CMACs; λ_j = 1 after a greedy action), `trace_step` the
eligibility traces of Q(λ) and SARSA(λ), accumulating or replacing, and
`trace_update` the step they weigh; `fold` and `unfold_actions` the cart-pole's
mirror symmetry, one set of weights for both halves of the state space;
`warp_angle` the CMAC's θ regions between given edges (pole.c's boxes). Beside
Figure 1-3's max, two on-policy brackets bootstrap from the ξ-greedy policy π the
learner follows: `sarsa_td_error` (the action k' it takes at x') and
`expected_sarsa_td_error` (the mean over `policy_probabilities`, π(i|x'), the
distribution `select_actions` draws from).
A failure (discount 0) bootstraps nothing; a trial cut at the time limit
(discount 1) bootstraps as usual. Every argument has a leading run axis B (one
seed per run); `rl.svic.SVIC` holds the arrays. `check_exploration` and
`check_target` document and check the `SVICConfig` fields of these rules.
"""

import math

import numpy as np

from rl.tabular.rules import greedy_probability, n_step_return
from tasks.cartpole_logic import ACTION_DIRECTIONS
from tasks.checks import check_count, is_real

__all__ = ["DECAY_UNITS", "MIRRORED_ACTIONS", "TARGETS", "check_exploration", "check_target",
           "expected_sarsa_td_error", "fold", "greedy_probability", "n_step_return",
           "policy_probabilities", "sarsa_td_error", "select_actions", "svic_td_error",
           "td_target", "trace_step", "trace_update", "unfold_actions", "warp_angle"]

DECAY_UNITS = ("steps", "trials")
TARGETS = ("max", "sarsa", "expected_sarsa")

# the action that pushes the other way: +F <-> -F, "no force" itself
MIRRORED_ACTIONS = np.array([int(np.flatnonzero(ACTION_DIRECTIONS == -d)[0])
                             for d in ACTION_DIRECTIONS])
MIRRORED_ACTIONS.flags.writeable = False


def svic_td_error(q_tm1_k, r_t, discount_t, q_t):
    """δ = r_t + discount_t · max_i q_t[..., i] − q_tm1_k, the bracket of Figure 1-3.

    Args:
      q_tm1_k: CMAC_k(x) of the action k taken, (...).
      r_t: the reward r, (...).
      discount_t: γ times the environment's discount, (...): 0 after a failure.
      q_t: CMAC_i(x') for every action i, (..., K).
    """
    return (np.asarray(r_t, dtype=float) + np.asarray(discount_t, dtype=float)
            * np.max(q_t, axis=-1) - np.asarray(q_tm1_k, dtype=float))


def sarsa_td_error(q_tm1_k, r_t, discount_t, q_t, a_t):
    """δ = r_t + discount_t · q_t[..., a_t] − q_tm1_k: SARSA's bracket, bootstrapping
    from the action a_t = k' the policy takes at x'.

    Args:
      q_tm1_k, r_t, discount_t: as `svic_td_error`'s, (...).
      q_t: CMAC_i(x') for every action i, (..., K).
      a_t: k', int (...), each in [0, K).
    """
    chosen = np.take_along_axis(np.asarray(q_t, dtype=float),
                                np.asarray(a_t, dtype=np.int64)[..., None], axis=-1)[..., 0]
    return (np.asarray(r_t, dtype=float) + np.asarray(discount_t, dtype=float) * chosen
            - np.asarray(q_tm1_k, dtype=float))


def policy_probabilities(q, xi):
    """π(i|x) of Figure 1-3's ξ-greedy choice (`select_actions`), (..., K):
    ξ/|G| for each of the |G| tied greedy actions G = argmax_i q_i, plus (1 − ξ)/K
    for every action.

    Args:
      q: CMAC_i(x), (..., K); xi: ξ, scalar or (...).
    """
    q = np.asarray(q, dtype=float)
    tied = q == q.max(axis=-1, keepdims=True)
    xi = np.asarray(xi, dtype=float)[..., None]
    return xi * tied / tied.sum(axis=-1, keepdims=True) + (1.0 - xi) / q.shape[-1]


def expected_sarsa_td_error(q_tm1_k, r_t, discount_t, q_t, greedy_probability):
    """δ = r_t + discount_t · Σ_i π(i|x') q_t[..., i] − q_tm1_k: expected SARSA's
    bracket under the ξ-greedy policy (`policy_probabilities`).

    Args:
      q_tm1_k, r_t, discount_t, q_t: as `svic_td_error`'s.
      greedy_probability: ξ of the choice at x', scalar or (...).
    """
    q_t = np.asarray(q_t, dtype=float)
    expected = np.sum(policy_probabilities(q_t, greedy_probability) * q_t, axis=-1)
    return (np.asarray(r_t, dtype=float) + np.asarray(discount_t, dtype=float) * expected
            - np.asarray(q_tm1_k, dtype=float))


def td_target(target, r_t, discount_t, q_t, greedy_probability, a_t=None):
    """What CMAC_k(x) moves toward under `SVICConfig.target` (the bracket plus
    CMAC_k(x)): r_t + discount_t · v, v = max_i q_t[..., i] ("max"), q_t[..., a_t]
    ("sarsa"; the expectation where a_t < 0, no k' following) or
    Σ_i π(i|x') q_t[..., i] ("expected_sarsa", π under ξ = greedy_probability).
    With r_t = 0 and discount_t = 1 it is x''s value, an n-step return's bootstrap."""
    if target == "max":
        return svic_td_error(0.0, r_t, discount_t, q_t)
    expected = expected_sarsa_td_error(0.0, r_t, discount_t, q_t, greedy_probability)
    if target == "expected_sarsa":
        return expected
    if target != "sarsa" or a_t is None:
        raise ValueError(f"target must be 'max', 'expected_sarsa' or 'sarsa' with a_t, "
                         f"got {target!r} and a_t {a_t!r}")
    a_t = np.asarray(a_t)
    return np.where(a_t >= 0, sarsa_td_error(0.0, r_t, discount_t, q_t, np.maximum(a_t, 0)),
                    expected)


def trace_step(traces, decay, addresses, k, replacing=False):
    """Eligibility traces after an action k at x, in place, for each run:
    e ← decay · e, then e_k[φ_k(x)] += 1 (accumulating traces), or, replacing
    (Singh and Sutton 1996), e_i[φ_i(x)] = 0 for every action i and e_k[φ_k(x)] = 1.

    Args:
      traces: e, float64 (B, K, M), changed in place.
      decay: γλ, or 0 at a trial's start or after Watkins' cut, (B,).
      addresses: φ_i(x), each action's storage elements at x, int (B, K, P).
      k: the action taken, int (B,).
      replacing: replacing traces instead of accumulating ones.
    """
    runs = np.arange(len(k))[:, None]
    traces *= np.asarray(decay, dtype=float)[:, None, None]
    taken = (runs, np.asarray(k)[:, None], addresses[runs[:, 0], k])
    if replacing:
        for i in range(traces.shape[1]):
            traces[runs, i, addresses[:, i]] = 0.0
        traces[taken] = 1.0
    else:
        np.add.at(traces, taken, 1.0)


def trace_update(weights, traces, decay, addresses, k, target, learning_rate,
                 replacing=False):
    """Q(λ)'s or SARSA(λ)'s step toward `target` for each run: δ = target − CMAC_k(x),
    the traces' `trace_step`, then w ← w + β δ e. Returns (w, e), new arrays.

    Args:
      weights: w, every action's storage, float64 (B, K, M).
      traces: e, float64 (B, K, M).
      decay, addresses, k, replacing: as `trace_step`'s.
      target: what CMAC_k(x) moves toward, (B,); learning_rate: β.
    """
    runs = np.arange(len(k))
    taken = addresses[runs, k]                          # φ_k(x), (B, P)
    error = target - weights[runs[:, None], k[:, None], taken].sum(axis=1) * (
        1.0 / taken.shape[1])
    traces = np.array(traces, dtype=float)
    trace_step(traces, decay, addresses, k, replacing)
    return weights + (learning_rate * error)[:, None, None] * traces, traces


def fold(x, mirror):
    """The cart-pole's mirror symmetry folded into the CMACs' input: the dynamics, the
    track and the balance rewards are unchanged by m(θ, θ̇, ẋ, x) = −(θ, θ̇, ẋ, x) with
    +F ↔ −F, so Q(x, k) = Q(m(x), m(k)); inputs with θ < 0 become m(x), and one set of
    weights serves both halves (a greedy policy then acts alike from either side).

    Args:
      x: inputs (θ, θ̇, ẋ[, x]), (..., d); mirror: whether to fold (bool).
    Returns:
      (x folded, flipped): float64 (..., d) and bool (...), where m was applied.
    """
    x = np.asarray(x, dtype=float)
    if not mirror:
        return x, np.zeros(x.shape[:-1], bool)
    flipped = x[..., 0] < 0
    return np.where(flipped[..., None], -x, x), flipped


def warp_angle(x, edges, lower, upper):
    """The CMACs' input with their θ regions between `edges`: θ = x[..., 0] mapped
    piecewise-linearly from [lower, *edges, upper] onto the n + 1 evenly spaced
    boundaries of [lower, upper] (n = len(edges) + 1 regions), so that a CMAC of n
    uniform regions along θ splits it at the edges (pole.c's ±1°, ±6° and 0). θ outside
    [lower, upper] goes to its end, where the CMAC would clip it. Without edges, x itself.

    Args:
      x: inputs (θ, ...), float64 (..., d); edges: θ's inner boundaries, increasing,
        inside (lower, upper); lower, upper: the CMAC's box along θ.
    """
    if not len(edges):
        return x
    x = np.array(x, dtype=float)
    x[..., 0] = np.interp(x[..., 0], (lower, *edges, upper),
                          np.linspace(lower, upper, len(edges) + 2))
    return x


def unfold_actions(actions, flipped):
    """The cart-pole's action for actions chosen on folded inputs (`fold`): m(k)
    (+F ↔ −F) where `flipped`, int64 (...)."""
    actions = np.asarray(actions)
    return np.where(flipped, MIRRORED_ACTIONS[actions], actions)


def select_actions(q, xi, draws):
    """Figure 1-3's choice for each run: returns (actions, greedy), int64 and bool (B,).

    With probability ξ (draws[:, 0] ≤ ξ) k = argmax_i q_i, ties broken by
    draws[:, 1]; else k = ⌊draws[:, 1] · K⌋. `greedy` is whether k is an argmax
    (an exploratory pick of a greedy action does not deviate from η).

    Args:
      q: CMAC_i(x), (B, K); xi: ξ, scalar or (B,); draws: uniform [0, 1), (B, 2).
    """
    q = np.asarray(q)
    num_actions = q.shape[1]
    tied = q == q.max(axis=1, keepdims=True)
    count = tied.sum(axis=1)
    pick = np.minimum((draws[:, 1] * count).astype(np.int64), count - 1)
    best = np.argmax(tied & (np.cumsum(tied, axis=1) == (pick + 1)[:, None]), axis=1)
    explore = np.minimum((draws[:, 1] * num_actions).astype(np.int64), num_actions - 1)
    actions = np.where(draws[:, 0] <= xi, best, explore)
    return actions, tied[np.arange(q.shape[0]), actions]


def check_exploration(config):
    """Checks `config`'s exploration fields, Figure 1-3's first line and Section 4's
    schedule (`select_actions`, `greedy_probability`); returns {field: value} of
    those it normalizes.

      greedy_probability: ξ (the chapter's 0.85: 15% exploration).
      exploration_decay: None for constant ξ, else τ of 1 − ξ_t = (1 − ξ) τ/(τ + t).
      decay_unit: what t counts: "steps" (learning steps) or "trials".
    """
    checked = {}
    if config.exploration_decay is not None:
        if not is_real(config.exploration_decay):
            raise TypeError(f"exploration_decay τ must be None or a real number, "
                            f"got {config.exploration_decay!r}")
        if not 0 < config.exploration_decay < math.inf:
            raise ValueError(f"exploration_decay τ must be positive and finite, "
                             f"got {config.exploration_decay!r}")
        checked["exploration_decay"] = float(config.exploration_decay)
    if config.decay_unit not in DECAY_UNITS:
        raise ValueError(f"decay_unit must be one of {DECAY_UNITS}, got {config.decay_unit!r}")
    return checked


def check_target(config):
    """Checks `config`'s fields of the update, Figure 1-3's third line and its options
    (`td_target`, `n_step_return`, `trace_step`); returns {field: value} of those it
    normalizes.

      learning_rate: β; discount: γ.
      target: what CMAC_k(x) moves toward, δ = target − CMAC_k(x), with
        d = γ·discount (0 after a failure) and π the ξ_t-greedy policy:
          "max" (Figure 1-3, off-policy): r + d · max_i CMAC_i(x');
          "sarsa": r + d · CMAC_k'(x'), k' the action the policy then takes at x'
            (chosen, from the seed's exploration stream, before the update; where
            no k' follows, at a trial cut by the time limit, the expectation
            below stands in);
          "expected_sarsa": r + d · Σ_i π(i|x') CMAC_i(x'), with
            π(i|x') = ξ_{t+1} [i greedy]/|argmax ties| + (1 − ξ_{t+1})/K, the
            distribution of Figure 1-3's choice at x' (`policy_probabilities`).
        Replay and Dyna need a target of (x, k, r, x') alone: "max" or
        "expected_sarsa"; multiresolution CMACs take every target.
      trace: λ of Watkins' Q(λ) (accumulating traces, cut after an exploratory
        action); with target "sarsa", SARSA(λ), whose traces decay by γλ after
        every action, never cut, as the target follows the behaviour policy;
        "expected_sarsa" refuses traces (its target follows no one action). 0 is
        Figure 1-3's one-step rule.
      replacing_traces: the traces replace instead of accumulating (Singh and
        Sutton 1996): after k at x, e_i[φ_i(x)] = 0 for every action i and
        e_k[φ_k(x)] = 1, so a state visited over and over cannot build a trace
        past 1 and overshoot with a large β. Needs trace > 0.
      return_steps: n of Section 4's n-step return with Watkins' cut (1 is
        Figure 1-3's rule): the update of (x_t, k_t) waits n steps and moves
        CMAC_k(x_t) toward G = r_t + γ B_{t+1}, B_j = r_j + γ B_{j+1} after a
        greedy action at x_j and B_j = max_i CMAC_i(x_j) after an exploratory one
        (the cut), B_{t+n} = max_i CMAC_i(x_{t+n}); a trial's end updates what it
        holds at once, a failure bootstrapping nothing. The on-policy targets
        take it without cuts, B_{t+n} = CMAC_k(x_{t+n}) of the action taken there
        (SARSA) or its expectation under π. It is the forward view of the
        traces' backward one, so it needs trace = 0.
    """
    return_steps = check_count("return_steps", config.return_steps, 1, 1000)
    if config.replacing_traces and not config.trace > 0:
        raise ValueError("replacing_traces needs traces (trace λ > 0)")
    if return_steps > 1 and config.trace > 0:
        raise ValueError("n-step returns (return_steps > 1) and Q(λ) traces (trace > 0) "
                         "are the forward and backward views of one idea: choose one")
    if config.target not in TARGETS:
        raise ValueError(f"target must be one of {TARGETS}, got {config.target!r}")
    if config.target == "expected_sarsa" and config.trace > 0:
        raise ValueError("expected SARSA's target averages over the next action, so no "
                         "trace follows it: use target='sarsa' for SARSA(λ), or trace = 0")
    return {"return_steps": return_steps}
