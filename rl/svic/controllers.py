"""Where a cart-pole controller comes from, by name: the command-line scripts that
run one (rendering, watching, evaluating) take the same `--controller` values, read
here by `load`.

    controller = controllers.load("runs/track")       # a run: its kept (b) policy, ...
    controller.taken     # "seed 0's kept (b) policy from runs/track/kept.json (kept ...)"
    controller.policy    # callable on observations: the greedy η of that seed
    task, task_kwargs = controller.task()                    # the run's own task
    controllers.load("runs/track/kept.json", seed=1, kept="a")   # (a), explicitly
    controllers.load("bang-bang")                             # tasks.controllers.BangBang

A trained source is a run directory or one of its bundles: kept.json (each seed's
greedy policy at its first balanced judgement, `rl.svic.policy_files.KeptPolicies`),
policies.json (the final ones) or checkpoint.json (the learner's latest). Learning
goes on after balance and can undo a controller, so a seed's kept policies come
first: kept (b), the one whose greedy trial lasted the time limit, then kept (a),
the weights after the learning trial that did; a run directory falls back to the
final policies, then (a run still training) to its checkpoint's. Without a seed,
the first seed of the first of those that holds one.
"""

import json
import pathlib
import typing

import tasks
from rl.svic import SVIC, cmac_weights
from rl.svic.policy_files import (CHECKPOINT, JUDGEMENT_LETTERS, KEPT, KEPT_KIND, KIND, POLICIES,
                                  KeptPolicies, PolicySet, load_policy_set)
from tasks import checks
from tasks.controllers import BangBang, RandomActions

BUILT_IN = ("bang-bang", "random")
KEPT_CHOICES = tuple(JUDGEMENT_LETTERS.values())     # ("b", "a"): the order a run prefers
EVALUATION = "evaluation.csv"       # `rl.experiments.training.evaluate_run`'s, not a policy
TASK_FIELDS = ("task", "track_limit", "force", "num_actions", "failure_angle_degrees")


class Controller(typing.NamedTuple):
    """A controller and where it came from.

    Attributes:
      policy: callable on cart-pole observations (or time steps): the action.
      taken: one line saying which policy of which file it is.
      source: what `load` was given.
      policies: for a trained seed, its policy as a one-seed `PolicySet` (config,
        (seed,), weights; `rl.svic.evaluation.evaluate(*policies)` takes it); None
        for a built-in controller.
    """

    policy: typing.Callable
    taken: str
    source: str
    policies: PolicySet | None = None

    def task(self, task=None, **options):
        """(task name, task_kwargs) of `tasks.load("cartpole", ...)`, without `random`.

        A trained policy runs on its run's task (`SVICConfig.task_kwargs`) unless
        `task` or `options` (`track_limit`, `force`, `num_actions`, ...: the task
        factory's) ask for another, which is refused: the policy never learned it.
        A built-in controller runs on `task` (default "balance") with `options`.

        Raises:
          ValueError: for a task the trained policy was not trained on, naming both.
        """
        if self.policies is None:
            tasks.load("cartpole", task or "balance", options)      # checks them
            return task or "balance", options
        config = self.policies.config
        if task is None and not options:
            return config.task, config.task_kwargs()
        trained = config.task_config()
        name = task or config.task
        asked = tasks.load("cartpole", name, options).task.config
        if any(getattr(asked, field) != getattr(trained, field) for field in TASK_FIELDS):
            raise ValueError(f"controller {self.source} was trained on "
                             f"{describe_task(trained)}; the task asked for is "
                             f"{'' if name == asked.task else name + ': '}"
                             f"{describe_task(asked, trained)}; omit --task and the task's "
                             "options to run it on its run's own task")
        return name, {**options, **config.task_kwargs()}


def describe_task(task_config, beside=None):
    """A `tasks.cartpole_logic.TaskConfig` in words: its reward and the fields that
    change what a policy meets (its failure angle where it differs from `beside`'s)."""
    track = ("an unbounded track" if task_config.track_limit is None
             else f"track_limit {task_config.track_limit:g}")
    angle = task_config.failure_angle_degrees
    shown = beside is not None and angle != beside.failure_angle_degrees
    return (f"{task_config.task} with {track}, force {task_config.force:g}, "
            f"num_actions {task_config.num_actions}"
            + (f", failure_angle_degrees {angle:g}" if shown else ""))


def load(source, seed=None, kept=None):
    """The controller `source` names, as a `Controller`.

    Args:
      source: "bang-bang", "random", or a trained SVIC run: its run directory,
        its kept.json, policies.json or checkpoint.json (module docstring).
      seed: for a trained run, which of its seeds (default: as the module
        docstring says); for "random", the action stream's seed (default 0);
        unused by "bang-bang".
      kept: None, or "b" or "a": that kept policy only (of a run directory or
        kept.json), with no fall-back.

    Raises:
      ValueError, TypeError: for a source that is neither built in nor a readable
        run, a seed or kept policy it does not hold, naming it.
    """
    if seed is not None:
        checks.check_seed("seed", seed)
    if kept is not None and kept not in KEPT_CHOICES:
        raise ValueError(f"kept must be one of {list(KEPT_CHOICES)}, got {kept!r}")
    if source in BUILT_IN:
        if kept is not None:
            raise ValueError(f"kept picks a trained run's kept policy; {source} is built in")
        if source == "bang-bang":
            return Controller(BangBang(), "bang-bang (tasks.controllers.BangBang)", source)
        stream = 0 if seed is None else seed
        return Controller(RandomActions(stream), f"random actions (stream {stream})", source)
    if not isinstance(source, (str, pathlib.Path)):
        raise TypeError(f"source must be a name or a path, got {source!r}")
    path = pathlib.Path(source)
    if path.is_dir():
        candidates = _run_candidates(path, kept)
    elif not path.exists():
        raise ValueError(f"controller {str(path)!r} is neither one of {list(BUILT_IN)} "
                         "nor an existing run directory or .json file")
    else:
        candidates = _file_candidates(path, kept)
    return _pick(str(source), candidates, seed)


class _Candidate(typing.NamedTuple):
    """Policies of one kind in one file, read only when they are looked at."""

    path: pathlib.Path
    name: str           # "kept (b)", "kept (a)", "final", "latest"
    read: typing.Callable       # () -> (PolicySet, {seed: a note}, the run's seeds)


def _pick(source, candidates, seed):
    """The first policy of `candidates` (best first) of `seed` (None: any)."""
    if not candidates:
        raise ValueError(f"{source} holds none of {KEPT}.json, {POLICIES}.json and "
                         f"{CHECKPOINT}.json; give --controller one of {list(BUILT_IN)} "
                         "or a training run")
    passed = []
    for candidate in candidates:
        policies, notes, seeds = candidate.read()
        chosen = policies.seeds[0] if seed is None and policies.seeds else seed
        if chosen in policies.seeds:
            index = policies.seeds.index(chosen)
            one = PolicySet(policies.config, (chosen,),
                            policies.weights[..., index:index + 1, :, :])
            detail = [notes[chosen]] if chosen in notes else []
            detail += [f"no {' or '.join(passed)} policy"] if passed else []
            taken = (f"seed {chosen}'s {candidate.name} policy from {candidate.path}"
                     + (f" ({'; '.join(detail)})" if detail else ""))
            return Controller(one.policy(chosen), taken, source, one)
        passed.append(candidate.name)
    what = "any seed" if seed is None else f"seed {seed}"
    raise ValueError(f"{source} holds no {' or '.join(passed)} policy of {what} "
                     f"(the run's seeds: {list(seeds)})")


def _kept(path, kept):
    """The candidates of kept.json at `path`: (b) then (a), or `kept`'s only."""
    policies = KeptPolicies.load(path)
    names = {letter: name for name, letter in JUDGEMENT_LETTERS.items()}

    def reader(judgement):
        def read():
            chosen = policies.policy_set(judgement)
            return chosen, {s: f"kept at trial {policies.trial(judgement, s)}"
                            for s in chosen.seeds}, policies.seeds
        return read

    if kept is not None and names[kept] not in policies.judgements:
        raise ValueError(f"{path} holds no kept ({kept}) policies: its run had no greedy "
                         "trials (greedy_trials false); take kept (a)")
    letters = [letter for letter in (KEPT_CHOICES if kept is None else (kept,))
               if names[letter] in policies.judgements]
    return [_Candidate(path, f"kept ({letter})", reader(names[letter])) for letter in letters]


def _final(path):
    def read():
        policies = load_policy_set(path)
        return policies, {}, policies.seeds
    return [_Candidate(path, "final", read)]


def _checkpoint(path):
    def read():
        learner = SVIC.load(path)
        seeds = tuple(learner.seeds)
        return (PolicySet(learner.config, seeds, cmac_weights(learner.cmac).copy()),
                {s: "its learner's last checkpoint" for s in seeds}, seeds)
    return [_Candidate(path, "latest", read)]


def _run_candidates(run_dir, kept):
    """The candidates of a run directory, best first (module docstring)."""
    files = {name: run_dir / f"{name}.json" for name in (KEPT, POLICIES, CHECKPOINT)}
    if kept is not None:
        if not files[KEPT].exists():
            raise ValueError(f"{run_dir} holds no {KEPT}.json to take a kept ({kept}) "
                             "policy from")
        return _kept(files[KEPT], kept)
    out = _kept(files[KEPT], None) if files[KEPT].exists() else []
    if files[POLICIES].exists():
        out += _final(files[POLICIES])
    elif files[CHECKPOINT].exists():
        out += _checkpoint(files[CHECKPOINT])
    return out


def _file_candidates(path, kept):
    """The candidates of one bundle's JSON at `path`, by its kind."""
    if path.name == EVALUATION:
        raise ValueError(f"{path} is an evaluation (each policy's share of unseen starts), "
                         f"not a policy; give its run directory {path.parent}")
    try:
        kind = json.loads(path.read_text()).get("kind")
    except (OSError, ValueError, AttributeError) as error:
        raise ValueError(f"{path} is not a saved run: {error}") from None
    if kept is not None and kind != KEPT_KIND:
        raise ValueError(f"kept picks a policy of a {KEPT}.json or a run directory; {path} "
                         f"is of kind {kind!r}")
    if kind == KEPT_KIND:
        return _kept(path, kept)
    if kind == "SVIC":
        return _checkpoint(path)
    if kind == KIND:
        return _final(path)
    raise ValueError(f"{path}: field 'kind' must be one of {[KEPT_KIND, KIND, 'SVIC']}, "
                     f"got {kind!r}")
