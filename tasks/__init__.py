"""Environments of the lab, loaded like `dm_control.suite`.

    env = tasks.load("howard", "taxicab", task_kwargs={"random": 0})

Each domain is a module with a `SUITE` (`dm_control.utils.containers.TaggedTasks`)
of factory functions; `ALL_TASKS` lists every `(domain, task)` pair.
"""

# First: chooses MUJOCO_GL (an off-screen backend) before dm_control and mujoco read it.
from tasks import gl  # noqa: F401, I001

# dm_control.utils.containers uses collections.abc without importing it.
import collections.abc
import inspect

from tasks import cartpole, howard

_DOMAINS = {"cartpole": cartpole, "howard": howard}

ALL_TASKS = tuple(
    (domain_name, task_name)
    for domain_name, domain in sorted(_DOMAINS.items())
    for task_name in domain.SUITE
)


def load(domain_name, task_name, task_kwargs=None, environment_kwargs=None):
    """Returns the environment `task_name` of domain `domain_name`.

    Mirrors `dm_control.suite.load`: `task_kwargs` go to the task factory (for
    instance `{"random": seed}`), `environment_kwargs` to the environment.

    Raises:
      ValueError: for an unknown domain or task; the message lists those that exist.
      TypeError: for a name that is not a string, or keyword arguments that are not
        a dict of them, naming the argument.
    """
    for name, value in (("domain_name", domain_name), ("task_name", task_name)):
        if not isinstance(value, str):
            raise TypeError(f"{name} must be a string, got {value!r}")
    if domain_name not in _DOMAINS:
        raise ValueError(
            f"unknown domain {domain_name!r}; domains are {sorted(_DOMAINS)}"
        )
    suite = _DOMAINS[domain_name].SUITE
    if task_name not in suite:
        raise ValueError(
            f"unknown task {task_name!r} of domain {domain_name!r}; "
            f"tasks are {sorted(suite)}"
        )
    for name, value in (("task_kwargs", task_kwargs), ("environment_kwargs", environment_kwargs)):
        if value is not None and not (isinstance(value, collections.abc.Mapping)
                                      and all(isinstance(key, str) for key in value)):
            raise TypeError(f"{name} must be None or a dict of keyword arguments, got {value!r}")
    task_kwargs = dict(task_kwargs or {})
    if environment_kwargs is not None:
        if "environment_kwargs" in task_kwargs:
            raise ValueError("give environment_kwargs once, not also inside task_kwargs")
        task_kwargs["environment_kwargs"] = environment_kwargs
    factory = suite[task_name]
    try:
        inspect.signature(factory).bind(**task_kwargs)
    except TypeError as error:
        raise TypeError(f"task_kwargs of {domain_name}/{task_name}: {error}") from None
    return factory(**task_kwargs)
