"""Tunes a learner's settings with Optuna's TPE: the fewest failures before balance.

    tune.py tune/svic-chapter-a.toml --out runs/tune-a
    tune.py tune/svic-chapter-a.toml --out runs/tune-a --trials 80     # 80 in all: adds more
    tune.py --experiment svic --judgement greedy --seeds 3000-3007 --report-seeds 4000-4031 \\
        --set max_trials=30 --float learning_rate=0.01:1:log --int num_partitions=2:8 \\
        --choice resolution=[3,3,3],[4,4,4] --trials 30 --out runs/tune
    tune.py spec.toml --storage postgresql://host/optuna --study a --out runs/a  # one of many

The search comes from a TOML file (experiment, judgement, seeds, report_seeds, trials,
[base], [params], quantile) or from the flags; --trials, --seed, --study, --quantile and
--storage apply to either. Each trial runs the learner on the tuning seeds and scores the
censored median (or --quantile) of failures before balance (an unbalanced seed counts as
its budget, max_trials), plus the budget times the share of seeds short of the quantile's
(rl.tune.shortfall_score); ties go to the larger share balanced. The study is kept in
--storage (default: study.db in the run directory), so the same command resumes a killed
run, and processes on several machines given one --storage URL and --study share its
trials. At the end the best settings, and the
base beside them, are re-run on the report seeds: config.json, trials.csv, best.json,
study.png, report.md. A bad range or field exits with status 2 before any work; Ctrl-C
stops with one line and status 130.
"""

import dataclasses
import json
import math
import sys

import optuna
from tqdm import tqdm

import cli
from rl import tune
from rl.experiments.registry import TUNABLE as EXPERIMENTS


def setting(text):
    """`name=value`, the value as JSON where it parses (numbers, true, [1, 2]), else text."""
    name, equals, value = text.partition("=")
    if not equals or not name.strip():
        raise ValueError(f"expected name=value, got {text!r}")
    try:
        return name.strip(), json.loads(value)
    except ValueError:
        return name.strip(), value


def parser():
    p = cli.Parser(description=__doc__.splitlines()[0])
    p.add_argument("spec", nargs="?", help="the tuning's TOML file")
    cli.add_out(p, "runs/tune")
    space = p.add_argument_group("the search, without a TOML file")
    space.add_argument("--experiment", choices=sorted(EXPERIMENTS), help="the learner")
    space.add_argument("--judgement", help="learning (default) or greedy (svic), chapter "
                                           "(ase_ace)")
    space.add_argument("--seeds", type=cli.seed_list, help="tuning seeds, e.g. 3000-3007")
    space.add_argument("--report-seeds", type=cli.seed_list,
                       help="seeds the best settings are reported on, none of --seeds")
    space.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                       help="a fixed setting (repeatable)")
    space.add_argument("--float", action="append", default=[], metavar="NAME=LOW:HIGH[:log]",
                       help="a float range to search (repeatable)")
    space.add_argument("--int", action="append", default=[], metavar="NAME=LOW:HIGH[:log]",
                       help="an integer range to search (repeatable)")
    space.add_argument("--choice", action="append", default=[], metavar="NAME=V1,V2",
                       help="choices to search, JSON values or words (repeatable)")
    p.add_argument("--trials", type=int, help="finished trials the study should hold")
    p.add_argument("--seed", type=int, help="the TPE sampler's seed (default 0)")
    p.add_argument("--study", help="the study's name (default: experiment-judgement)")
    p.add_argument("--quantile", type=float,
                   help="score the censored Q-quantile of failures (default 0.5, the median; "
                        "0.9 asks that 9 seeds in 10 balance)")
    p.add_argument("--storage", metavar="URL",
                   help="an Optuna storage URL (default: sqlite:///OUT/study.db)")
    p.add_argument("--no-report", action="store_true",
                   help="only run trials: leave the report-seed re-run to another process")
    return p


def _from_flags(args):
    if args.experiment is None or args.seeds is None or args.report_seeds is None:
        raise ValueError("without a TOML file, --experiment, --seeds and --report-seeds are "
                         "needed")
    params = [tune.Param.from_flag(kind, text) for kind, texts in
              (("float", args.float), ("int", args.int), ("categorical", args.choice))
              for text in texts]
    return tune.Tuning(EXPERIMENTS[args.experiment], params, args.seeds, args.report_seeds,
                       args.judgement or "learning", dict(map(setting, args.set)))


def parse(argv=None):
    """The tuning, its storage URL and the run directory; a bad search, or a study
    that holds another search, exits with status 2 before any trial runs."""
    p = parser()
    args = p.parse_args(argv)
    try:
        if args.spec is not None:
            if (args.experiment or args.judgement or args.seeds or args.report_seeds
                    or args.set or args.float or args.int or args.choice):
                raise ValueError("give a TOML file or the search's flags (--experiment, "
                                 "--seeds, ...), not both")
            tuning = tune.Tuning.from_toml(args.spec, EXPERIMENTS)
        else:
            tuning = _from_flags(args)
        overrides = {k: getattr(args, k) for k in ("trials", "seed", "study", "quantile")
                     if getattr(args, k) is not None}
        tuning = dataclasses.replace(tuning, **overrides)
        url = tune.storage_url(args.out, args.storage)
        study = tune.open_study(tuning, url)
    except (TypeError, ValueError) as error:
        p.error(str(error))
    return tuning, url, study, args


def main(argv=None):
    optuna.logging.set_verbosity(optuna.logging.ERROR)     # a failed trial raises anyway
    tuning, url, study, args = parse(argv)
    todo = max(0, tuning.trials - len(tune.finished(study)))
    print(f"{todo} of {tuning.trials} trials to run in study {tuning.study!r} "
          f"({tune.shown_url(url)})")
    best = math.inf
    try:
        with tqdm(total=todo, desc="trials", unit="trial") as bar:
            def progress(trial):
                nonlocal best
                if trial.value is not None:
                    best = min(best, trial.value)
                    bar.set_postfix(best=f"{best:g}", refresh=False)
                bar.update()
            _, results = tune.run(tuning, args.out, url, progress, not args.no_report)
    except ValueError as error:         # e.g. no complete trial to report
        sys.exit(f"tune.py: {error}")
    except KeyboardInterrupt:
        raise cli.Interrupted(f"study {tuning.study!r} keeps its finished trials; the same "
                              "command goes on") from None
    if results is not None:
        r, b = results["report"], results["base_report"]
        unit = tuning.experiment.unit(tuning.judgement)
        print(f"best: {results['searched']} (trial {results['provenance']['best_trial']}); "
              f"on the report seeds median {r['median']:g} {unit}, {r['balanced']:.0%} "
              f"balanced (base: {b['median']:g}, {b['balanced']:.0%})")
    print(f"wrote {args.out}")
    return args.out


if __name__ == "__main__":
    cli.main_interruptible(main)
