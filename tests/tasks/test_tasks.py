"""`tasks.load`, dm_control.suite's way of loading an environment: its names and arguments
checked."""

import pytest

import tasks


def test_load_rejects_unknown_names():
    with pytest.raises(ValueError, match="domains are .*howard"):
        tasks.load("nowhere", "taxicab")
    with pytest.raises(ValueError, match="tasks are .*taxicab.*two_state"):
        tasks.load("howard", "bus")
    assert ("howard", "taxicab") in tasks.ALL_TASKS and ("howard", "two_state") in tasks.ALL_TASKS


@pytest.mark.parametrize("args, kwargs, name", [
    ((["howard"], "taxicab"), {}, "domain_name"), (({"a": 1}, "taxicab"), {}, "domain_name"),
    (("howard", ["taxicab"]), {}, "task_name"), (("howard", None), {}, "task_name"),
    (("howard", "taxicab"), {"task_kwargs": [("random", 0)]}, "task_kwargs"),
    (("howard", "taxicab"), {"task_kwargs": "random"}, "task_kwargs"),
    (("howard", "taxicab"), {"task_kwargs": {1: 0}}, "task_kwargs"),
    (("howard", "taxicab"), {"task_kwargs": {"seed": 0}}, "task_kwargs"),
    (("howard", "taxicab"), {"environment_kwargs": [1]}, "environment_kwargs"),
    (("howard", "taxicab"), {"task_kwargs": {"random": True}}, "random"),
    (("cartpole", "balance"), {"task_kwargs": {"random": True}}, "random"),
])
def test_load_names_the_argument_at_fault(args, kwargs, name):
    with pytest.raises(TypeError, match=name):
        tasks.load(*args, **kwargs)


def test_load_takes_environment_kwargs_once():
    with pytest.raises(ValueError, match="environment_kwargs"):
        tasks.load("howard", "taxicab", {"environment_kwargs": {}}, environment_kwargs={})
    assert tasks.load("howard", "taxicab", environment_kwargs={"step_limit": 3}).step_limit == 3
