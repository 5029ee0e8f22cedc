"""Trains SVIC controllers into a run directory; resumes a killed run; evaluates one.

    train_svic.py --runs 4 --trials 50 --out runs/svic          # seeds 0-3
    train_svic.py --seeds 10-13 --task balance_continuous --trace 0.8
    train_svic.py --resume runs/svic                             # after a kill
    train_svic.py --evaluate runs/svic --starts 100              # kept and final policies
    train_svic.py --runs 8 --watch 3                             # seed 3 live in a browser

The run directory holds config.json, trials.csv (one row per trial and seed, written
as each ends), checkpoint.json (+ .npz), kept.json (+ .npz: each seed's greedy policy
at its first balanced judgement, (b) greedy and (a) learning, as it happens),
policies.json (+ .npz: every seed's final greedy policy) and training.png. Learning
goes on after balance and can undo a controller: --evaluate runs each seed's kept
and final policies from --starts unseen starts (`rl.svic.evaluation`; --episodes is the
flag's former name) and prints, and writes to evaluation.csv, the share of starts
each lasts the time limit from. Every SVICConfig field is a flag (bools true/false,
tuples as comma lists, none for None). --watch [SEED] streams one seed (default:
the first) to MuJoCo Studio's web viewer while the batch trains: its latest state
at a steady frame rate, as learning runs faster than real time (`rl.svic.watching`).
"""

import collections
import contextlib
import pathlib
import sys

from tqdm import tqdm

import cli
import live
from rl.svic.evaluation import TARGET_SHARE
from rl.experiments import markdown, training
from rl.svic import SVICConfig, presets
from rl.svic.trials import DONE
from rl.svic.watching import SeedStream

FIRST = object()     # --watch without a seed: the run's first


def parser():
    p = cli.Parser(description=__doc__.splitlines()[0])
    cli.add_out(p, "runs/svic")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--seeds", type=cli.seed_list,
                       help="seeds, e.g. 0-3 or 0,4,9 (default: 0)")
    which.add_argument("--runs", type=int, help="seeds 0..N-1 (default: 1)")
    p.add_argument("--trials", type=int, help=f"learning trials per seed at most, SVICConfig's "
                                              f"max_trials (default: {SVICConfig.max_trials})")
    p.add_argument("--checkpoint-every", type=int, default=1000,
                   help="ticks between checkpoints (default: 1000)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--resume", type=pathlib.Path, metavar="RUN_DIR",
                      help="continue the killed run in RUN_DIR")
    mode.add_argument("--evaluate", type=pathlib.Path, metavar="RUN_DIR",
                      help="run RUN_DIR's kept and final greedy policies from unseen starts")
    p.add_argument("--starts", "--episodes", dest="starts", type=int, default=100,
                   help="--evaluate: unseen starts per policy (default: 100)")
    p.add_argument("--eval-time-limit", type=float,
                   help="--evaluate: s a policy must last from a start (default: the run's "
                        "time_limit)")
    p.add_argument("--watch", type=int, nargs="?", const=FIRST, metavar="SEED",
                   help="stream seed SEED (default: the first) live to a browser")
    p.add_argument("--preset", metavar="NAME",
                   help=f"start from SVICConfig.preset(NAME), tuned settings with their "
                        f"provenance ({', '.join(presets.presets()) or 'none yet'}); the "
                        f"flags given change them (default: the chapter's settings)")
    live.add_flags(p)
    cli.add_config_flags(p, SVICConfig, skip=("max_trials",), describe=cli.SVIC_FLAGS)
    return p


def main(argv=None):
    p = parser()
    args = p.parse_args(argv)
    if args.evaluate and args.watch is not None:
        p.error("--watch goes with training, not --evaluate")
    if args.watch not in (None, FIRST) and not args.resume and args.watch not in seeds(args):
        p.error(f"argument --watch: seed {args.watch} is not one of the seeds {seeds(args)}")
    view = live.open_view(p, args) if args.watch is not None else None
    with view or contextlib.nullcontext():
        try:
            if args.evaluate:
                return evaluate(p, args)
            out, learner, log = start(p, args)
            stream = None if view is None else SeedStream(
                view, learner, learner.seeds[0] if args.watch == FIRST else args.watch)
        except ValueError as error:
            p.error(str(error))
        return train(out, learner, log, args, stream)


def start(p, args):
    """The run directory, learner and trial log: a new run or a resumed one."""
    if args.resume:
        given = [f"--{n}" for n in ("seeds", "runs", "trials") if getattr(args, n) is not None]
        given += ["--preset"] * (args.preset is not None)
        given += [f"--{name.replace('_', '-')}" for name in cli.changed_config_flags(
            args, SVICConfig)]
        if given:
            p.error(f"--resume goes on with the run's own settings; drop {', '.join(given)}")
        return (args.resume, *training.resume(args.resume))
    overrides = {} if args.trials is None else {"max_trials": args.trials}
    base = None
    if args.preset is not None:
        try:
            base = SVICConfig.preset(args.preset)
        except ValueError as error:
            p.error(f"argument --preset: {error}")
    config = cli.config_from_args(p, args, SVICConfig, base=base, **overrides)
    if args.runs is not None and args.runs < 1:
        p.error(f"--runs must be at least 1, got {args.runs}")
    return (args.out, *training.start(args.out, config, seeds(args)))


def seeds(args):
    """The seeds of a new run: --seeds, or 0..--runs-1."""
    return args.seeds or list(range(args.runs or 1))


def judgements(config):
    """The judgements of balance in use: (letter, name, what it asks, the prefix of its
    TrialRecord field and `summarize` keys)."""
    used = [("a", "learning", f"the learning trial lasts the time limit "
                              f"({config.time_limit:g} s)", "")]
    if config.greedy_trials:
        used.append(("b", "greedy", "a greedy trial after it does", "greedy_"))
    return used


def balanced_seeds(records, config):
    """{prefix: the seeds some record of `records` shows balanced}, one entry for each
    judgement in use (`judgements`)."""
    return {prefix: {r.seed for r in records if getattr(r, f"{prefix}balanced")}
            for *_, prefix in judgements(config)}


def balanced_line(balanced, learner):
    """`balanced: 3/4 learning (a), 4/4 greedy (b)`, from `balanced_seeds`."""
    return "balanced: " + ", ".join(f"{len(balanced[prefix])}/{learner.num_runs} {name} "
                                    f"({letter})"
                                    for letter, name, _, prefix in judgements(learner.config))


def judged(row, prefix):
    """One judgement of a `summarize` row in words."""
    trial, failures = row[f"{prefix}balanced_trial"], row[f"{prefix}failures"]
    if trial is None:
        return f"not balanced in {count(row['trials'], 'trial')} ({count(failures, 'failure')})"
    return f"balanced at trial {trial} after {count(failures, 'failure')}"


def count(number, noun):
    return f"{number} {noun}{'s' * (number != 1)}"


def trials_ahead(learner, counts):
    """The trials the run will have recorded at its end, as far as is known now: each
    finished seed's own (`counts`, its records so far), each learning seed's budget."""
    done = learner.trials.phase == DONE
    return sum(counts.get(seed, 0) if finished else learner.config.max_trials
               for seed, finished in zip(learner.seeds, done))


def train(out, learner, log, args, stream):
    counts = collections.Counter(record.seed for record in learner.records)
    balanced = balanced_seeds(learner.records, learner.config)     # a resumed run's too
    with tqdm(total=trials_ahead(learner, counts), initial=len(learner.records),
              desc="trials", unit="trial", postfix=balanced_line(balanced, learner)) as bar:
        def progress(record):
            counts[record.seed] += 1
            for prefix, seeds in balanced.items():
                if getattr(record, f"{prefix}balanced"):
                    seeds.add(record.seed)
            bar.total = trials_ahead(learner, counts)      # seeds that stop end sooner
            bar.set_postfix_str(balanced_line(balanced, learner), refresh=False)
            bar.update()
        try:
            training.train(out, learner, log, checkpoint_every=args.checkpoint_every,
                           progress=progress, on_tick=stream)
        except KeyboardInterrupt:
            bar.close()
            if (pathlib.Path(out) / f"{training.CHECKPOINT}.json").exists():
                raise cli.Interrupted(f"{out} keeps its last checkpoint; go on with "
                                      f"--resume {out}") from None
            raise cli.Interrupted(f"{out} holds no checkpoint yet; start it again") from None
    used = judgements(learner.config)
    print("balanced: " + "; ".join(f"({letter}) {asks}" for letter, _, asks, _ in used))
    for row in learner.summary():
        print(f"seed {row['seed']}: " + "; ".join(f"{name} ({letter}) {judged(row, prefix)}"
                                                  for letter, name, _, prefix in used))
    print(balanced_line(balanced_seeds(learner.records, learner.config), learner))
    print(f"wrote {out} (kept.json: each seed's policy at its first balanced judgement; "
          "policies.json: the final ones; compare them with --evaluate)")
    return out


POLICY_NAMES = {"kept_greedy": "kept (b)", "kept_learning": "kept (a)", "final": "final"}


def evaluate(p, args):
    """--evaluate: the shares of unseen starts the run's kept and final policies last
    the time limit from, as a table and evaluation.csv."""
    if args.starts < 1:
        p.error(f"argument --starts: must be at least 1, got {args.starts}")
    if args.eval_time_limit is not None and not 0 < args.eval_time_limit < float("inf"):
        p.error(f"argument --eval-time-limit: must be positive and finite, "
                f"got {args.eval_time_limit:g}")
    try:
        config = training.load_policy_set(args.evaluate / training.POLICIES).config
    except ValueError as error:
        p.error(str(error))
    limit = config.time_limit if args.eval_time_limit is None else args.eval_time_limit
    with cli.run_steps_bar(limit) as steps:      # every start's steps
        rows = training.evaluate_run(args.evaluate, starts=args.starts,
                                     time_limit=args.eval_time_limit, progress=steps)
    path = training.write_evaluation(rows, args.evaluate / training.EVALUATION)
    names = [name for name in POLICY_NAMES if f"{name}_share" in rows[0]]
    print(f"share of {args.starts} unseen starts per seed that last {limit:g} s "
          "(kept: the policy at the seed's first balanced judgement; final: after its last "
          "trial)")
    header = ["seed", *(f"{POLICY_NAMES[n]} {what}" for n in names for what in ("trial",
                                                                                 "lasts"))]
    table = [[r["seed"], *(cell for n in names for cell in (
        shown(r[f"{n}_trial"]), shown(r[f"{n}_share"], "{:.0%}")))] for r in rows]
    print(markdown.table(header, table))
    for name in names:
        held = [r for r in rows if r[f"{name}_share"] != ""]
        good = sum(r[f"{name}_share"] >= TARGET_SHARE for r in held)
        print(f"{POLICY_NAMES[name]}: {good}/{len(rows)} seeds last {limit:g} s from at least "
              f"{TARGET_SHARE:.0%} of starts ({len(held)} have one)")
    print(f"wrote {path}")
    return args.evaluate


def shown(value, form="{}"):
    """A cell of the --evaluate table: "—" where the run has no such policy."""
    return "—" if value == "" else form.format(value)


if __name__ == "__main__":
    sys.exit(0 if cli.main_interruptible(main) else 1)
