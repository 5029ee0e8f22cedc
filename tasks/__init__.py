"""Environments of the lab, loaded like `dm_control.suite`.

    env = tasks.load("howard", "taxicab", task_kwargs={"random": 0})

Each domain is a module with a `SUITE` (`dm_control.utils.containers.TaggedTasks`)
of factory functions; `ALL_TASKS` lists every `(domain, task)` pair. Where
Gymnasium is installed, importing the package registers every task as a
Gymnasium id (`tasks.gym`).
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


def load(domain_name, task_name, task_kwargs=None, environment_kwargs=None,
         visualize_reward=False):
    """Returns the environment `task_name` of domain `domain_name`.

    Mirrors `dm_control.suite.load`: `task_kwargs` go to the task factory (for
    instance `{"random": seed}`), `environment_kwargs` to the environment, and
    `visualize_reward` to the task: the cart-pole's colours then show how far it
    is from failing (`tasks.cartpole`); the tabular tasks are not rendered and
    take only False.

    Raises:
      ValueError: for an unknown domain or task (the message lists those that
        exist), or visualize_reward=True for a tabular task.
      TypeError: for a name that is not a string, keyword arguments that are not
        a dict of them, or a visualize_reward that is not a bool, naming the argument.
    """
    for name, value in (("domain_name", domain_name), ("task_name", task_name)):
        if not isinstance(value, str):
            raise TypeError(f"{name} must be a string, got {value!r}")
    if not isinstance(visualize_reward, bool):
        raise TypeError(f"visualize_reward must be a bool, got {visualize_reward!r}")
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
    env = factory(**task_kwargs)
    if visualize_reward:
        if not hasattr(env, "task"):        # not a dm_control environment
            raise ValueError(f"visualize_reward must be False for {domain_name}/{task_name}, "
                             "which is not rendered")
        env.task.visualize_reward = True
    return env


try:
    from tasks import gym
except ModuleNotFoundError as error:    # Gymnasium, the `gym` extra, is not installed
    if error.name != "gymnasium":
        raise
else:
    gym.register()
