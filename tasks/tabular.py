"""A finite MDP as a `dm_env.Environment`, with the chapter's generative model.

The environment holds `transitions[x, u, x']` = ρ_{x,x'}(u), `rewards[x, u, x']` =
R(x, u, x') and `available[x, u]`. Observations are the state index and the mask
of actions available in it; the action is an action index. It is continuing
(discount 1 every step; the learner owns γ) unless given a `step_limit`, at which
an episode is truncated. `simulate(x, u)` is Simulate(x, u) of Figure 1-1, from
any state, without touching the episode.
"""

import collections
import json
import numbers
import pathlib
import tomllib

import dm_env
import numpy as np
from dm_env import specs

from tasks import checks, mdp


def _names(names, count, kind):
    if names is None:
        return tuple(str(i) for i in range(count))
    names = tuple(names)
    if len(names) != count or not all(isinstance(n, str) for n in names):
        raise ValueError(f"{kind} names must be {count} strings, got {names!r}")
    if len(set(names)) != count:
        raise ValueError(f"{kind} names must be distinct, got {names!r}")
    return names


def as_action_index(action, num_actions):
    """Returns `action` as an int in [0, num_actions), or raises ValueError.

    Accepts Python and numpy integers, 0-d integer arrays, and floats that are
    whole numbers; rejects booleans, NaN, fractions and anything with a shape.
    """
    array = np.asarray(action)
    if array.shape != () or array.dtype.kind not in "iuf" or isinstance(action, bool):
        raise ValueError(
            f"action must be a scalar integer in [0, {num_actions}), got {action!r}"
        )
    value = array.item()
    if isinstance(value, float) and not (np.isfinite(value) and value == int(value)):
        raise ValueError(f"action must be a whole number in [0, {num_actions}), got {action!r}")
    if not 0 <= value < num_actions:
        raise ValueError(f"action {action!r} is outside [0, {num_actions})")
    return int(value)


class TabularMDP(dm_env.Environment):
    """A finite MDP with an action mask, as a dm_env environment.

    Args:
      transitions: ρ_{x,x'}(u) as an (S, U, S) array.
      rewards: R(x, u, x') as an (S, U, S) array.
      available: (S, U) mask of the actions available in each state (default all).
      state_names, action_names: labels for users; default "0", "1", ...
      step_limit: steps after which an episode is truncated (default: never).
      initial_distribution: probabilities of the first state (default uniform,
        the chapter's Random(X)).
      random: seed or `numpy.random.Generator` for all of the environment's draws.
    """

    def __init__(self, transitions, rewards, available=None, *, state_names=None,
                 action_names=None, step_limit=None, initial_distribution=None, random=None):
        self._transitions, self._rewards, self._available = mdp.validate(
            transitions, rewards, available)
        num_states, num_actions = self._available.shape
        self._state_names = _names(state_names, num_states, "state")
        self._action_names = _names(action_names, num_actions, "action")
        if step_limit is not None and (
                isinstance(step_limit, bool) or not isinstance(step_limit, numbers.Integral)
                or step_limit < 1):
            raise ValueError(f"step_limit must be None or an integer >= 1, got {step_limit!r}")
        self._step_limit = step_limit
        if initial_distribution is None:
            initial_distribution = np.full(num_states, 1.0 / num_states)
        initial_distribution = checks.check_real_array("initial_distribution",
                                                       initial_distribution)
        if (initial_distribution.shape != (num_states,)
                or not np.all(np.isfinite(initial_distribution))
                or np.any(initial_distribution < 0)
                or abs(initial_distribution.sum() - 1) > mdp.SUM_TOLERANCE):
            raise ValueError(
                f"initial_distribution must be {num_states} non-negative probabilities "
                f"summing to 1, got {initial_distribution!r}"
            )
        self._initial_distribution = initial_distribution
        self._simulate = mdp.Simulator(self._transitions, self._rewards)
        self._random = np.random.default_rng(checks.check_seed("random", random))
        self._state = None
        self._steps = 0
        self._reset_next_step = True

    # The MDP, read-only.
    transitions = property(lambda self: self._transitions.copy(), doc="ρ_{x,x'}(u), (S, U, S).")
    rewards = property(lambda self: self._rewards.copy(), doc="R(x, u, x'), (S, U, S).")
    available = property(lambda self: self._available.copy(), doc="Action mask, (S, U).")
    state_names = property(lambda self: self._state_names)
    action_names = property(lambda self: self._action_names)
    num_states = property(lambda self: self._available.shape[0])
    num_actions = property(lambda self: self._available.shape[1])
    step_limit = property(lambda self: self._step_limit)
    state = property(lambda self: self._state, doc="The current state index (None before reset).")

    def reset(self):
        self._state = int(self._random.choice(self.num_states, p=self._initial_distribution))
        self._steps = 0
        self._reset_next_step = False
        return dm_env.restart(self._observation())

    def step(self, action):
        """Takes `action` in the current state; on a fresh or ended episode, resets."""
        if self._reset_next_step:
            return self.reset()
        action = self.check_action(self._state, action)
        next_state, reward = self._simulate(self._state, action, self._random.random())
        self._state = int(next_state)
        self._steps += 1
        if self._step_limit is not None and self._steps >= self._step_limit:
            self._reset_next_step = True
            return dm_env.truncation(float(reward), self._observation())
        return dm_env.transition(float(reward), self._observation())

    def simulate(self, state, action):
        """Simulate(x, u) -> (x', r): one draw of the generative model from any state."""
        if isinstance(state, bool) or not isinstance(state, numbers.Integral) \
                or not 0 <= state < self.num_states:
            raise ValueError(f"state must be an integer in [0, {self.num_states}), got {state!r}")
        action = self.check_action(int(state), action)
        next_state, reward = self._simulate(int(state), action, self._random.random())
        return int(next_state), float(reward)

    def check_action(self, state, action):
        """Returns `action` as an index available in `state`, or raises ValueError."""
        action = as_action_index(action, self.num_actions)
        if not self._available[state, action]:
            allowed = np.flatnonzero(self._available[state])
            raise ValueError(
                f"action {action} ({self._action_names[action]!r}) is not available in state "
                f"{state} ({self._state_names[state]!r}); available actions are "
                f"{allowed.tolist()} {[self._action_names[u] for u in allowed]}"
            )
        return action

    def _observation(self):
        return collections.OrderedDict(
            state=np.asarray(self._state, dtype=np.int64),
            available=self._available[self._state].copy(),
        )

    def observation_spec(self):
        return collections.OrderedDict(
            state=specs.DiscreteArray(self.num_states, dtype=np.int64, name="state"),
            available=specs.Array((self.num_actions,), bool, name="available"),
        )

    def action_spec(self):
        return specs.DiscreteArray(self.num_actions, dtype=np.int64, name="action")


_FILE_FIELDS = {"transitions", "rewards", "available", "states", "actions"}


def load_file(path, **kwargs):
    """Builds a `TabularMDP` from a JSON or TOML file (by its suffix).

    The file holds `transitions` and `rewards`, nested (S, U, S) lists, and
    optionally `available` (an (S, U) list of booleans), `states` and `actions`
    (lists of names). `kwargs` go to `TabularMDP` (step_limit, random, ...). Rows
    of unavailable actions are not read as probabilities; fill them with zeros.

    Raises:
      ValueError: naming the file and the field at fault.
    """
    path = pathlib.Path(path)
    if path.suffix not in (".json", ".toml"):
        raise ValueError(f"{path}: an MDP file must end in .json or .toml")
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ValueError(f"{path}: cannot be read: {error}") from None
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not UTF-8 text: {error}") from None
    try:
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except RecursionError:
        raise ValueError(f"{path}: nested too deeply to parse") from None
    except ValueError as error:     # the decoders' errors, and integers of too many digits
        raise ValueError(f"{path}: not valid {path.suffix[1:].upper()}: {error}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: the top level must be a table of fields")
    unknown = set(data) - _FILE_FIELDS
    if unknown:
        raise ValueError(f"{path}: unknown field(s) {sorted(unknown)}; fields are "
                         f"{sorted(_FILE_FIELDS)}")
    arrays = {}
    for field, dtype, rank in (("transitions", np.float64, 3), ("rewards", np.float64, 3),
                               ("available", bool, 2)):
        if field not in data:
            if field == "available":
                continue
            raise ValueError(f"{path}: missing field {field!r}")
        try:
            array = np.array(data[field], dtype=object)
            if array.ndim != rank:
                raise ValueError
            if dtype is bool and not all(isinstance(v, bool) for v in array.flat):
                raise ValueError
            if dtype is not bool and not all(checks.is_real(v) for v in array.flat):
                raise ValueError
            arrays[field] = array.astype(dtype)
        except OverflowError:
            raise ValueError(f"{path}: field {field!r} holds an integer too large for a "
                             "float (beyond about 1.8e308)") from None
        except (ValueError, TypeError, RecursionError):
            kind = "booleans" if dtype is bool else "numbers"
            raise ValueError(f"{path}: field {field!r} must be a rectangular {rank}-D array "
                             f"of {kind}") from None
    names = {}
    for field in ("states", "actions"):
        if field in data:
            if not isinstance(data[field], list):
                raise ValueError(f"{path}: field {field!r} must be a list of names")
            names[field] = data[field]
    try:
        return TabularMDP(arrays["transitions"], arrays["rewards"], arrays.get("available"),
                          state_names=names.get("states"), action_names=names.get("actions"),
                          **kwargs)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None
