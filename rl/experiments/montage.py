"""The learning montage: one seed's SVIC learning trials, from its first failures to its
first balanced trial, as a video (the chapter's Figure 1-4 as a person would watch it).

SVIC learns with `SVICConfig()`'s settings, as in Figure 1-4, on backend="environments",
whose learning and greedy environments are `tasks.rendering.Recording`s: the video shows
the states of the learning run itself, step by step, not a replay. A seed's trials are
the same on either backend and in any batch, so these are the trials that seed has in
Figure 1-4. Balance is SVIC's: a learning trial that lasts the time limit or, with the
default greedy trials, the greedy trial after a learning trial that does; the montage
shows every learning trial up to it, then that greedy trial. Each trial follows a title
card; a long trial (the balanced one lasts 600 s) is cut to its first and last seconds,
with a card saying so. The last seconds of the balanced trial are also written as a
short GIF at 50 fps, every step: a GIF's frame delays are whole hundredths of a
second, 2 here, which Chromium and Firefox play as written (they raise delays of 0
and 1 hundredth to 10, as the oldest viewers did).

A run that has trained the seed already at the same learner settings (Figure 1-4's
batch, whose trials for a seed are these) can hand its records over: the learner
then stops where its balanced trial's greedy trial starts, and that trial (600 s,
30,000 steps, most of the training's time) is run on the same recorded environment
by the learner's greedy policy, as the learner would run it (a greedy trial learns
nothing), and checked against the record.

    results = run(MontageConfig(seed=0))
    write(results, "out/montage")    # montage.mp4, balancing.gif, trials.csv, report.md
"""

import dataclasses
import pathlib
import time

from rl.common import io
from rl.experiments import common, summary
from rl.svic import SVIC, SVICConfig, seed_streams
import tasks
from tasks import checks, rendering, video
from tasks.cartpole_logic import CONTROL_TIMESTEP

BALANCING_GIF = "balancing.gif"
GIF_FPS = rendering.FPS         # every step: a frame delay of 2 hundredths of a second


@dataclasses.dataclass(frozen=True)
class MontageConfig:
    """The montage's settings; the learner's are `SVICConfig`'s (the chapter's).

    Attributes:
      seed: the seed whose trials are shown (Figure 1-4's seeds are 0-63).
      max_trials: the trial budget; a seed that has not balanced by then shows them all.
      time_limit: s a trial must last to balance (the chapter's 600).
      learner: a JSON object of SVICConfig fields to change ("" for none).
      width, height: the video's pixels (even, up to 1920×1080).
      fps: frames per second, 50 (every 0.02 s step) or 50/k (every k-th step).
      video: the montage's file name, an .mp4 or a .gif.
      card_seconds: how long each trial's title card shows.
      head_seconds, tail_seconds: what a long trial keeps of its start and its end.
      gif_seconds: the balancing GIF's length, the end of the balanced trial (0: none).
    """

    seed: int = 0
    max_trials: int = 100
    time_limit: float = 600.0
    learner: str = ""
    width: int = 640
    height: int = 480
    fps: int = 50
    video: str = "montage.mp4"
    card_seconds: float = 1.0
    head_seconds: float = 3.0
    tail_seconds: float = 2.0
    gif_seconds: float = 4.0

    def __post_init__(self):
        checks.check_count("seed", self.seed, minimum=0)
        checks.check_count("max_trials", self.max_trials)
        if pathlib.PurePath(self.video).name != self.video:
            raise ValueError(f"video must be a file name, got {self.video!r}")
        rendering.stride(self.fps)
        video.VideoWriter.check(self.video, self.width, self.height, self.fps)
        rendering.Renderer.check(self.width, self.height)
        for name in ("card_seconds", "head_seconds", "tail_seconds"):
            checks.positive_number(name, getattr(self, name))
        if self.gif_seconds:
            checks.positive_number("gif_seconds", self.gif_seconds)
            video.VideoWriter.check(BALANCING_GIF, self.width, self.height, GIF_FPS)
        self.svic_config()              # validates time_limit and learner

    def svic_config(self) -> SVICConfig:
        overrides = common.learner_overrides(self.learner)
        svic = SVICConfig(**{"max_trials": self.max_trials, "time_limit": self.time_limit,
                             **overrides})
        if svic.greedy_starts != 1:
            raise ValueError("the montage shows one greedy trial after a learning trial: "
                             f"learner's greedy_starts must be 1, got {svic.greedy_starts}")
        return svic


def run(config, progress=None, trained=None):
    """Trains `config.seed` until its first balanced trial, learning or greedy (or its
    budget), recording every trial; `progress` on each `TrialRecord`. Returns a dict:
    config, svic, records, learning and greedy (each trial's States), wall_s.

    `trained`: None, or (SVICConfig, records) of a run that trained the seed already
    (its `TrialRecord`s; any max_trials): where they reach a balanced trial, the
    greedy trial after it is run outside the learner (see the module docstring).
    """
    svic = config.svic_config()
    known = _known_records(config, svic, trained)
    members = dict(zip(seed_streams(config.seed)[:2], ("learning", "greedy")))
    recordings = {}

    def load(domain, task, task_kwargs):
        env = tasks.load(domain, task, task_kwargs)
        if task_kwargs["random"] in members:
            env = recordings[members[task_kwargs["random"]]] = rendering.Recording(env)
        return env

    start = time.perf_counter()
    learner = SVIC(svic, [config.seed], backend="environments", load=load)
    records = []
    if known is None:
        for record in learner.train():
            records.append(record)
            if progress is not None:
                progress(record)
            if record.balanced or record.greedy_balanced:
                break
    else:
        records = _train_then_replay(learner, known, recordings["greedy"], progress)
    results = {"config": config, "svic": svic, "records": records,
               "wall_s": time.perf_counter() - start}
    for role, steps in (("learning", "steps"), ("greedy", "greedy_steps")):
        trials = iter(recordings[role].trials)
        results[role] = [next(trials) if getattr(r, steps) >= 0 else [] for r in records]
        for record, states in zip(records, results[role]):
            if states and len(states) != getattr(record, steps) + 1:
                raise RuntimeError(f"{role} trial {record.trial} recorded {len(states) - 1} "
                                   f"steps, but the learner took {getattr(record, steps)}")
    return results


def _known_records(config, svic, trained):
    """`trained`'s records of the seed up to its first balanced trial, or None where
    they do not reach one within the budget; ValueError if they are another learner's."""
    if trained is None:
        return None
    other, records = trained
    if not isinstance(other, SVICConfig):
        raise TypeError(f"trained must be (SVICConfig, records), got {trained!r}")
    if dataclasses.replace(other, max_trials=svic.max_trials) != svic:
        raise ValueError("trained: its SVICConfig differs from the montage's learner "
                         "(beyond max_trials)")
    own = [r for r in records if r.seed == config.seed]
    if [r.trial for r in own] != list(range(1, len(own) + 1)):
        raise ValueError(f"trained: seed {config.seed}'s records are not its trials 1, 2, ...")
    end = next((i for i, r in enumerate(own) if r.balanced or r.greedy_balanced), None)
    if end is None or own[end].trial > svic.max_trials:
        return None
    return own[:end + 1]


def _train_then_replay(learner, known, greedy_env, progress):
    """The learner's trials before the last of `known`, then its greedy trial run on
    `greedy_env` by the learner's greedy policy; the records, checked against `known`."""
    last, records = known[-1], []
    while True:
        if learner.done:
            raise ValueError(f"trained: this learner ended before trial {last.trial}")
        for record in learner.step():
            if record.as_dict() != known[len(records)].as_dict():
                raise ValueError(f"trained: {known[len(records)]} is not this learner's "
                                 f"{record}")
            records.append(record)
            if progress is not None:
                progress(record)
        if len(records) == len(known):
            return records
        live = learner.live_state(0)
        if live.greedy and live.trial == last.trial:
            break
    policy, steps = learner.policy(0), 0
    observation = greedy_env.task.get_observation(greedy_env.physics)   # after its reset
    while True:
        timestep = greedy_env.step(policy(observation))
        steps += 1
        if timestep.last():
            break
        observation = timestep.observation
    if steps != last.greedy_steps or (timestep.discount == 1.0) != last.greedy_balanced:
        raise ValueError(f"trained: the greedy trial after trial {last.trial} lasted "
                         f"{steps} steps here, {last.greedy_steps} in the record")
    records.append(last)
    if progress is not None:
        progress(last)
    return records


def segments(results):
    """(title card lines, States) of each trial shown: every learning trial, and the
    greedy trial after the last one where that is the balanced one."""
    out, failures = [], 0
    limit = results["svic"].time_limit
    seed = results["config"].seed
    for record, states in zip(results["records"], results["learning"]):
        seconds = record.steps * CONTROL_TIMESTEP
        outcome = (f"balanced: lasted the {limit:g} s limit" if record.balanced else
                   f"failed after {seconds:.2f} s" if record.failed else
                   f"ended after {seconds:.2f} s")
        out.append(((f"Trial {record.trial}", outcome,
                     f"{failures} failures before it, seed {seed}"), states))
        failures += record.failed
    last = results["records"][-1] if results["records"] else None
    if last is not None and last.greedy_balanced and not last.balanced:
        out.append(((f"After trial {last.trial}: a greedy trial",
                     "exploration and learning off",
                     f"balanced: lasted the {limit:g} s limit"),
                    results["greedy"][-1]))
    return out


def items(results):
    """The montage's Cards and States, in trial order."""
    config = results["config"]
    return rendering.montage(segments(results), config.card_seconds, config.head_seconds,
                             config.tail_seconds)


def balanced(results):
    """The States of the balanced trial (the last one shown), or None."""
    last = results["records"][-1] if results["records"] else None
    if last is None or not (last.balanced or last.greedy_balanced):
        return None
    return segments(results)[-1][1]


def report(results):
    config, records = results["config"], results["records"]
    failures = sum(r.failed for r in records)
    last = records[-1] if records else None
    if last is not None and last.balanced:
        outcome = f"learning trial {last.trial} balanced after {failures - last.failed} failures"
    elif last is not None and last.greedy_balanced:
        outcome = (f"after learning trial {last.trial} ({failures} failures) a greedy trial "
                   f"(no exploration, no learning) balanced")
    else:
        outcome = f"no trial balanced within {len(records)} ({failures} failures)"
    gif = (f"\n![the last {config.gif_seconds:g} s of the balanced trial]({BALANCING_GIF})\n"
           if balanced(results) is not None and config.gif_seconds else "")
    return f"""## The learning montage (Figure 1-4 as a video)

Seed {config.seed} learning with SVIC's default settings (`SVICConfig()`, the chapter's
where it gives them; balance judged by a {config.time_limit:g} s trial): {outcome}.
[{config.video}]({config.video}) shows every learning trial in order, then the balanced
one, each after a title card, as the learning run itself went (its states were recorded
step by step); trials longer than {config.head_seconds + config.tail_seconds + 1:g} s are
cut to their first {config.head_seconds:g} s and last {config.tail_seconds:g} s.
{config.width}×{config.height} at {config.fps} fps (real time), the tracking camera; the
arrow on the cart is the action's force, the text gives the trial, its time, the pole's
angle and the last reward. Training took {results['wall_s']:.1f} s.
{gif}"""


def write(results, out, progress=None):
    """Writes the montage, the balancing GIF, trials.csv, summary.json (no rows: one
    seed's video checks no claim) and report.md into `out`; `progress(1)` after each
    frame. Returns `out`."""
    out = pathlib.Path(out)
    config = results["config"]
    header, rows = common.record_rows(results["records"])
    io.write_csv_atomic(out / "trials.csv", header, rows)
    rendering.render(out / config.video, items(results), config.width, config.height,
                     fps=config.fps, progress=progress)
    states = balanced(results)
    if states is not None and config.gif_seconds:
        tail = states[-round(config.gif_seconds * rendering.FPS):]
        rendering.render(out / BALANCING_GIF, tail, config.width, config.height,
                         fps=GIF_FPS, progress=progress)
    summary.write([], out)
    io.write_text_atomic(out / "report.md", report(results))
    return out


def frame_count(results):
    """The frames `write` renders (for a progress bar)."""
    config = results["config"]
    count = rendering.frame_count(items(results), config.fps)
    if balanced(results) is not None and config.gif_seconds:
        count += round(config.gif_seconds * GIF_FPS)
    return count
