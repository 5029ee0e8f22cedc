"""The explicit model and its optimal control as pure functions of arrays (any leading batch
shape `...`): the least-squares affine fit per action, the linear model x' = A x + B u + c
it gives, the discrete Riccati equation's solution P, and the controllers that use them.

With d the state's dimension and K the actions, a model is W (..., K, d+1, d), one fit per
action k: x' ≈ x + [x, 1] · W_k. Fitting the change x' − x, not x', makes the ridge shrink
toward "the state stays", which is right for the directions the data barely excite (the
cart position, say, which the dynamics do not depend on).
"""

import numpy as np

RICCATI_TOLERANCE = 1e-12       # relative change of P at which the doubling stops
RICCATI_ITERATIONS = 64         # doublings at most: a horizon of 2^64 steps
DIVERGED = 1e100                # |P| past which the recursion is taken to diverge


def features(x):
    """[x, 1], (..., d+1), of states x (..., d)."""
    x = np.asarray(x, dtype=np.float64)
    return np.concatenate([x, np.ones(x.shape[:-1] + (1,))], axis=-1)


def transition_sums(x, x_next):
    """One transition's terms of the running sums: gram = [x, 1]ᵀ[x, 1] (..., d+1, d+1)
    and cross = [x, 1]ᵀ(x' − x) (..., d+1, d)."""
    phi = features(x)
    change = np.asarray(x_next, dtype=np.float64) - np.asarray(x, dtype=np.float64)
    return phi[..., :, None] * phi[..., None, :], phi[..., :, None] * change[..., None, :]


def fit_affine(gram, cross, ridge):
    """W = (gram + ridge·I)⁻¹ cross (..., d+1, d): the W minimising
    Σ |x' − x − [x, 1] W|² + ridge |W|² over the transitions summed in gram and cross."""
    gram = np.asarray(gram, dtype=np.float64)
    return np.linalg.solve(gram + ridge * np.eye(gram.shape[-1]), cross)


def predict(models, x):
    """x'_k = x + [x, 1] · W_k of every action, (..., K, d), from models W (..., K, d+1, d)
    and states x (..., d)."""
    x = np.asarray(x, dtype=np.float64)
    return x[..., None, :] + np.einsum("...i,...kij->...kj", features(x), models)


def linear_model(models, directions):
    """The linear model x' = A x + B u + c of per-action fits W (..., K, d+1, d), where
    action k pushes with u = directions[k] (the force over F: +1, −1, 0).

    A is I plus the mean of the fits' linear parts; B and c are the least-squares line
    through the fits' offsets against u (with two actions ±1, B is half their difference
    and c their mean).

    Returns:
      A (..., d, d), B (..., d, 1), c (..., d).
    """
    models = np.asarray(models, dtype=np.float64)
    u = np.asarray(directions, dtype=np.float64)
    d = models.shape[-1]
    linear = np.swapaxes(models[..., :d, :], -1, -2)        # (..., K, d, d): Δx = L_k x
    offsets = models[..., d, :]                             # (..., K, d)
    A = np.eye(d) + linear.mean(axis=-3)
    centred = u - u.mean()
    slope = np.einsum("k,...kj->...j", centred, offsets) / (centred @ centred)
    c = offsets.mean(axis=-2) - slope * u.mean()
    return A, slope[..., None], c


def solve_dare(A, B, Q, R):
    """P of the discrete algebraic Riccati equation
    P = Q + AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA, by the structure-preserving doubling
    algorithm: iteration j gives the Riccati recursion's P after 2^j steps from P = Q.
    Each matrix of the batch stops at its own convergence, so its P does not depend on
    the others.

    Args:
      A: (..., d, d).
      B: (..., d, m).
      Q: (d, d) or (..., d, d), positive definite.
      R: (m, m) or (..., m, m), positive definite.

    Returns:
      (P (..., d, d), converged (...) bool): where (A, B) is not stabilisable the
      recursion grows without bound and converged is false (P is then meaningless).
    """
    A = np.array(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    G = B @ np.linalg.solve(np.asarray(R, dtype=np.float64), np.swapaxes(B, -1, -2))
    G = np.broadcast_to(G, A.shape).copy()
    H = np.broadcast_to(np.asarray(Q, dtype=np.float64), A.shape).copy()
    eye = np.eye(A.shape[-1])
    converged = np.zeros(A.shape[:-2], bool)
    stopped = converged.copy()
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(RICCATI_ITERATIONS):
            inverse = np.linalg.inv(eye + G @ H)
            At = np.swapaxes(A, -1, -2)
            H_next = H + At @ H @ inverse @ A
            G_next = G + A @ inverse @ G @ At
            A_next = A @ inverse @ A
            scale = np.abs(H_next).max(axis=(-1, -2))
            finite = np.isfinite(scale) & (scale < DIVERGED)
            now = ~stopped & finite & (
                np.abs(H_next - H).max(axis=(-1, -2)) <= RICCATI_TOLERANCE * scale)
            going = (~stopped & finite)[..., None, None]
            H = np.where(going, H_next, H)
            G = np.where(going, G_next, G)
            A = np.where(going, A_next, A)
            converged |= now
            stopped |= now | ~finite
            if stopped.all():
                break
    return H, converged


def lqr_gain(A, B, P, R):
    """K = (R + BᵀPB)⁻¹ BᵀPA (..., m, d): the optimal control u = −K x of cost-to-go xᵀPx."""
    Bt = np.swapaxes(B, -1, -2)
    return np.linalg.solve(R + Bt @ P @ B, Bt @ P @ A)


def lqr_actions(gain, x, directions):
    """The action whose push u = directions[k] lies nearest the LQR force −K x (the sign
    of the force, with two actions ±1), int64 (...), from K (..., 1, d), x (..., d)."""
    force = -np.einsum("...j,...j->...", gain[..., 0, :], x)
    gap = np.abs(np.asarray(directions, dtype=np.float64) - force[..., None])
    return np.argmin(gap, axis=-1)


def lookahead_costs(models, x, value, state_weights, action_weight, directions, horizon,
                    failed, failure_cost):
    """The model's cost of every sequence of `horizon` actions from x, by exhaustive search:

        Σ_{t<n} [R u_t² + failure_cost·failed(x_{t+1})] + Σ_{0<t<n} x_tᵀ Q x_t + x_nᵀ P x_n

    (n = horizon, u_t = directions[k_t]; each x_{t+1} from the action's own fit, so
    the lookahead sees what the linearisation leaves out; with n = 1, the one-step
    Bellman choice on the LQR value).

    Args:
      models: W (B, K, d+1, d); x: (B, d); value: P (B, d, d); state_weights: Q's
        diagonal (d,); action_weight: R; directions: (K,); horizon: n >= 1;
      failed: states (B, S, d) -> bool (B, S), the task's failure rule;
      failure_cost: the cost of each step that ends in a failed state.

    Returns:
      float64 (B, K^n): sequence s takes k_t = digit t of s in base K, k_0 the most
      significant, so the first action of s is s // K^(n-1).
    """
    u2 = np.asarray(directions, dtype=np.float64) ** 2
    num_actions = len(u2)
    states = np.asarray(x, dtype=np.float64)[:, None, :]        # (B, S, d), S = K^t
    costs = np.zeros(states.shape[:2])
    for t in range(horizon):
        states = predict(models[:, None], states)              # (B, S, K, d)
        states = states.reshape(len(states), -1, states.shape[-1])
        costs = np.repeat(costs, num_actions, axis=1) + np.tile(action_weight * u2,
                                                                costs.shape[1])
        if t + 1 < horizon:
            costs += np.einsum("bsj,j,bsj->bs", states, state_weights, states)
        else:
            costs += np.einsum("bsi,bij,bsj->bs", states, value, states)
        costs += failure_cost * failed(states)
    return costs


def lookahead_actions(costs, num_actions):
    """The first action of each row's cheapest sequence (`lookahead_costs`), int64 (B,);
    a non-finite cost (a model that diverges) counts as infinite."""
    costs = np.where(np.isfinite(costs), costs, np.inf)
    per_first = costs.reshape(len(costs), num_actions, -1).min(axis=-1)
    return np.argmin(per_first, axis=-1)
