"""The tabular MDP environment `tasks.tabular.TabularMDP`: dm_env conformance, seeding,
actions, limits, validation, user files."""

import json

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

import tasks
from tasks import howard
from tasks.tabular import TabularMDP, load_file


class _MaskedActions:
    """Picks random actions among those available in the current state."""

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        for _ in range(60):
            state = self.environment.state
            mask = (self.environment.available[state] if state is not None
                    else np.ones(self.environment.num_actions, bool))
            yield int(rng.choice(np.flatnonzero(mask)))


class TaxicabTest(_MaskedActions, test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return tasks.load("howard", "taxicab", task_kwargs={"random": 0})


class TwoStateTest(_MaskedActions, test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return tasks.load("howard", "two_state", task_kwargs={"random": 0})


class StepLimitTest(_MaskedActions, test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return tasks.load("howard", "taxicab", task_kwargs={"random": 1},
                          environment_kwargs={"step_limit": 7})


def test_seed_fixes_the_trajectory():
    def trajectory(seed):
        env = tasks.load("howard", "taxicab", task_kwargs={"random": seed})
        steps = [env.reset()] + [env.step(1) for _ in range(50)]
        return [(int(s.observation["state"]), s.reward) for s in steps]

    assert trajectory(3) == trajectory(3)
    assert trajectory(3) != trajectory(4)


def test_transition_frequencies_follow_the_table():
    env = tasks.load("howard", "taxicab", task_kwargs={"random": 0})
    outcomes = np.array([env.simulate(0, 2)[0] for _ in range(20000)])
    frequencies = np.bincount(outcomes, minlength=3) / outcomes.size
    np.testing.assert_allclose(frequencies, [1 / 4, 1 / 8, 5 / 8], atol=0.012)


def test_simulate_rewards_match_the_outcome():
    env = tasks.load("howard", "taxicab", task_kwargs={"random": 0})
    for _ in range(200):
        x_next, r = env.simulate(2, 1)
        assert r == howard.TAXICAB_REWARDS[2, 1, x_next]


@pytest.mark.parametrize("action", [2, 3, -1, 1.5, float("nan"), np.array([0, 1]), True, "a"])
def test_bad_action_raises_and_leaves_the_state(action):
    env = tasks.load("howard", "taxicab", task_kwargs={"random": 0})
    env.reset()
    while env.state != 1:  # state "2" has no action c
        env.step(0)
    with pytest.raises(ValueError, match="state 1|action"):
        env.step(action)
    assert env.state == 1
    assert env.step(1).step_type == dm_env.StepType.MID


def test_unavailable_action_message_names_the_allowed_ones():
    env = tasks.load("howard", "taxicab")
    with pytest.raises(ValueError, match=r"not available in state 1 \('2'\).*\[0, 1\]"):
        env.simulate(1, 2)


def test_whole_float_actions_are_accepted():
    env = tasks.load("howard", "two_state", task_kwargs={"random": 0})
    env.reset()
    assert env.step(np.float64(1.0)).reward in (-0.1, 0.0)


def test_step_limit_truncates_with_discount_one():
    env = tasks.load("howard", "taxicab", environment_kwargs={"step_limit": 3})
    env.reset()
    steps = [env.step(0) for _ in range(3)]
    assert [s.step_type for s in steps][-1] == dm_env.StepType.LAST
    assert steps[-1].discount == 1.0
    assert env.step(0).step_type == dm_env.StepType.FIRST


def test_continuing_by_default():
    env = tasks.load("howard", "two_state", task_kwargs={"random": 0})
    env.reset()
    assert all(env.step(0).step_type == dm_env.StepType.MID for _ in range(1000))


def _valid_mdp():
    return (howard.TAXICAB_TRANSITIONS.copy(), howard.TAXICAB_REWARDS.copy(),
            howard.TAXICAB_AVAILABLE.copy())


@pytest.mark.parametrize("corrupt, message", [
    (lambda p, r, a: p.__setitem__((0, 1, 2), 0.5), r"transitions\[0, 1, :\] sums to"),
    (lambda p, r, a: p.__setitem__((2, 0, 1), -0.25), r"transitions\[2, 0, 1\]"),
    (lambda p, r, a: p.__setitem__((2, 0, 1), np.nan), r"transitions\[2, 0, 1\]"),
    (lambda p, r, a: r.__setitem__((1, 1, 0), np.inf), r"rewards\[1, 1, 0\]"),
    (lambda p, r, a: a.__setitem__(1, False), "state 1 has no available action"),
    (lambda p, r, a: a.__setitem__((1, 2), True), r"transitions\[1, 2, :\] sums to 0"),
])
def test_construction_names_the_fault(corrupt, message):
    transitions, rewards, available = _valid_mdp()
    corrupt(transitions, rewards, available)
    with pytest.raises(ValueError, match=message):
        TabularMDP(transitions, rewards, available)


def test_construction_checks_shapes_and_names():
    transitions, rewards, available = _valid_mdp()
    with pytest.raises(ValueError, match="shape"):
        TabularMDP(transitions[:, :2], rewards, available)
    with pytest.raises(ValueError, match="shape"):
        TabularMDP(transitions, rewards, available[:2])
    with pytest.raises(ValueError, match="state names"):
        TabularMDP(transitions, rewards, available, state_names=("1", "2"))
    with pytest.raises(ValueError, match="step_limit"):
        TabularMDP(transitions, rewards, available, step_limit=0)


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_load_json_file_equals_the_builtin(tmp_path):
    data = {"transitions": howard.TAXICAB_TRANSITIONS.tolist(),
            "rewards": howard.TAXICAB_REWARDS.tolist(),
            "available": howard.TAXICAB_AVAILABLE.tolist(),
            "states": ["1", "2", "3"], "actions": ["a", "b", "c"]}
    env = load_file(_write(tmp_path, "taxi.json", json.dumps(data)), random=5)
    builtin = tasks.load("howard", "taxicab", task_kwargs={"random": 5})
    np.testing.assert_array_equal(env.transitions, builtin.transitions)
    assert env.action_names == builtin.action_names
    assert [env.step(0).reward for _ in range(20)] == [builtin.step(0).reward for _ in range(20)]


def test_load_toml_file(tmp_path):
    text = """
states = ["x1", "x2"]
actions = ["u1", "u2"]
transitions = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [0.0, 1.0]]]
rewards = [[[0.0, -1.0], [-0.1, 0.0]], [[0.0, 0.0], [0.0, 0.0]]]
"""
    env = load_file(_write(tmp_path, "two.toml", text))
    np.testing.assert_array_equal(env.transitions, howard.TWO_STATE_TRANSITIONS)
    assert env.state_names == ("x1", "x2")


@pytest.mark.parametrize("text, message", [
    ('{"rewards": [[[0]]]}', "missing field 'transitions'"),
    ('{"transitions": [[[1]]], "rewards": [[[0]]], "colour": 1}', "unknown field"),
    ('{"transitions": [[[1, 0], [1]]], "rewards": [[[0, 0]]]}', "field 'transitions'"),
    ('{"transitions": [[["x"]]], "rewards": [[[0]]]}', "field 'transitions'"),
    ('{"transitions": [[[1]]], "rewards": [[[0]]], "available": [[1]]}', "field 'available'"),
    ('{"transitions": [[[0.5]]], "rewards": [[[0]]]}', r"transitions\[0, 0, :\] sums"),
    ('{"transitions": [[[1]]], "rewards": [[[0]]], "states": "abc"}', "field 'states'"),
    ('{"transitions": [[[true]]], "rewards": [[[0]]]}', "field 'transitions'"),
    ("{not json", "not valid JSON"),
])
def test_malformed_file_names_the_field(tmp_path, text, message):
    with pytest.raises(ValueError, match=message):
        load_file(_write(tmp_path, "bad.json", text))


def test_file_suffix_is_checked(tmp_path):
    with pytest.raises(ValueError, match=".json or .toml"):
        load_file(_write(tmp_path, "mdp.yaml", "a: 1"))


def test_non_utf8_file_names_the_path(tmp_path):
    path = tmp_path / "latin.json"
    path.write_bytes(b'{"states": ["\xe9"]}')
    with pytest.raises(ValueError, match="latin.json: not UTF-8"):
        load_file(path)


_HUGE = "1" + "0" * 400
_DEEP = "[" * 100_000 + "]" * 100_000


@pytest.mark.parametrize("name, text, message", [
    ("big.json", f'{{"transitions": [[[{_HUGE}]]], "rewards": [[[0]]]}}', "too large"),
    ("big.json", f'{{"transitions": [[[1]]], "rewards": [[[-{_HUGE}]]]}}', "too large"),
    ("big.toml", f"transitions = [[[{_HUGE}]]]\nrewards = [[[0]]]", "too large"),
    ("digits.json", '{"transitions": [[[1' + "0" * 5000 + ']]]}', "not valid JSON"),
    ("deep.json", f'{{"transitions": {_DEEP}, "rewards": 1}}', "nested too deeply"),
    ("deep.json", '{"a":' * 100_000 + "1" + "}" * 100_000, "nested too deeply"),
    ("deep.toml", f"transitions = {_DEEP}", "nested too deeply"),
    ("deep.json", '{"transitions": ' + "[" * 70 + "1" + "]" * 70 + ', "rewards": 1}',
     "field 'transitions'"),
    ("inf.json", '{"transitions": [[[1]]], "rewards": [[[1e400]]]}', "not finite"),
    ("missing.json", None, "cannot be read"),
])
def test_hostile_file_is_a_value_error_naming_it(tmp_path, name, text, message):
    path = tmp_path / name if text is None else _write(tmp_path, name, text)
    with pytest.raises(ValueError, match=message) as error:
        load_file(path)
    assert str(path) in str(error.value)


_P, _R, _A = howard.TAXICAB_TRANSITIONS, howard.TAXICAB_REWARDS, howard.TAXICAB_AVAILABLE


@pytest.mark.parametrize("kwargs, name", [
    ({"transitions": _P + 0j}, "transitions"), ({"rewards": _R + 1j}, "rewards"),
    ({"rewards": _R.astype(str)}, "rewards"), ({"transitions": _P.astype(object)}, "transitions"),
    ({"available": _A + 0j}, "available"),
    ({"initial_distribution": np.full(3, 1 / 3) + 0j}, "initial_distribution"),
    ({"initial_distribution": ["a", "b", "c"]}, "initial_distribution"),
    ({"random": True}, "random"), ({"random": 1.5}, "random"), ({"random": "0"}, "random"),
    ({"random": np.bool_(False)}, "random"),
])
def test_tabular_mdp_refuses_silent_coercions(kwargs, name):
    args = {"transitions": _P, "rewards": _R, "available": _A, **kwargs}
    with pytest.raises(TypeError, match=name):
        TabularMDP(args.pop("transitions"), args.pop("rewards"), args.pop("available"), **args)
