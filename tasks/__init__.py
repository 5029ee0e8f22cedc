"""Environments of the lab, loaded like `dm_control.suite`.

    env = tasks.load("howard", "taxicab", task_kwargs={"random": 0})

Each domain is a module with a `SUITE` (`dm_control.utils.containers.TaggedTasks`)
of factory functions; `ALL_TASKS` lists every `(domain, task)` pair.
"""

# dm_control.utils.containers uses collections.abc without importing it.
import collections.abc  # noqa: F401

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
    """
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
    task_kwargs = dict(task_kwargs or {})
    if environment_kwargs is not None:
        task_kwargs["environment_kwargs"] = environment_kwargs
    return suite[task_name](**task_kwargs)
