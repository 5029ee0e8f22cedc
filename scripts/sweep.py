"""Runs a sweep (configurations × seeds of an experiment) on a local pool or a Dask cluster.

    sweep.py study.toml --out runs/study                          # local pool, one per core
    sweep.py study.toml --out runs/study --scheduler tcp://host:8786
    sweep.py study.toml --out runs/study --local-cluster 2        # Dask on this machine
    sweep.py --experiment svi --seeds 0-99 --grid greedy_probability=0.5,0.85,1.0 \\
        --set steps=5000 --out runs/xi

The sweep comes from a TOML file (experiment, seeds, [base], [grid], [[variants]]) or
from the flags. The run directory gets sweep.json (the sweep, its fingerprint, the
lab's version and the lock's hash), results.jsonl (one line per finished job, with
per-seed results, versions, wall time, or the error and its traceback) and the
summary: summary.md, summary.csv and sweep_<setting>.png. Killed at any moment, the
same command finishes the rest; a directory made by another sweep is refused. Dask's
logs below WARNING (its scheduler's and workers' start-up and connections) are shown
only with --verbose.
"""

import json
import os
import sys

from tqdm import tqdm

import cli
from rl.runners import sweep
from rl.experiments import sweep_summary
from rl.experiments.registry import EXPERIMENTS


def setting(text):
    """`name=value`, the value as JSON where it parses (numbers, true, [1, 2]), else text."""
    name, equals, value = text.partition("=")
    if not equals or not name.strip():
        raise ValueError(f"expected name=value, got {text!r}")
    try:
        return name.strip(), json.loads(value)
    except ValueError:
        return name.strip(), value


def values(text):
    """`name=v1,v2,...` (JSON values, or plain text split at commas)."""
    name, equals, rest = text.partition("=")
    if not equals or not name.strip():
        raise ValueError(f"expected name=v1,v2,..., got {text!r}")
    try:
        parsed = json.loads(f"[{rest}]")
    except ValueError:
        parsed = [part.strip() for part in rest.split(",")]
    return name.strip(), parsed


def parser():
    p = cli.Parser(description=__doc__.splitlines()[0])
    p.add_argument("spec", nargs="?", help="the sweep's TOML file")
    cli.add_out(p, "runs/sweep")
    p.add_argument("--experiment", choices=sorted(EXPERIMENTS),
                   help="without a TOML file: the experiment")
    p.add_argument("--seeds", type=cli.seed_list, help="without a TOML file: e.g. 0-7")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a base setting (repeatable)")
    p.add_argument("--grid", action="append", default=[], metavar="NAME=V1,V2",
                   help="a swept setting and its values (repeatable)")
    engine = p.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="local worker processes (default: one per core; 1 runs here)")
    engine.add_argument("--scheduler", metavar="ADDRESS",
                        help="a Dask scheduler, e.g. tcp://host:8786")
    engine.add_argument("--local-cluster", type=int, metavar="N",
                        help="start a Dask LocalCluster of N worker processes")
    p.add_argument("--retries", type=int, default=1, help="Dask retries per job (default: 1)")
    p.add_argument("--verbose", action="store_true", help="show Dask's INFO logs on stderr")
    return p


def parse(argv=None):
    """The sweep, the engine and the run directory (checked to be this sweep's)."""
    p = parser()
    args = p.parse_args(argv)
    try:
        if args.spec is not None:
            if args.experiment or args.seeds or args.set or args.grid:
                raise ValueError("give a TOML file or --experiment/--seeds/--set/--grid, "
                                 "not both")
            spec = sweep.Sweep.from_toml(args.spec, EXPERIMENTS)
        else:
            if args.experiment is None or args.seeds is None:
                raise ValueError("without a TOML file, --experiment and --seeds are needed")
            spec = sweep.Sweep(EXPERIMENTS[args.experiment], args.seeds,
                               dict(map(setting, args.set)), dict(map(values, args.grid)))
        engine = sweep.Engine(workers=args.workers, scheduler=args.scheduler,
                              local_cluster=args.local_cluster, retries=args.retries,
                              verbose=args.verbose)
        args.out.mkdir(parents=True, exist_ok=True)
        sweep.claim(spec, args.out)
    except (TypeError, ValueError) as error:
        p.error(str(error))
    return spec, engine, args.out


def main(argv=None):
    spec, engine, out = parse(argv)
    todo = len(spec.jobs()) - sum(r["status"] == "ok" for r in sweep.load(out, spec))
    print(f"{todo} of {len(spec.jobs())} jobs to run on {engine.describe()}")
    try:
        with tqdm(total=todo, desc="jobs", unit="job") as bar:
            records = sweep.run(spec, out, engine, progress=lambda _: bar.update())
    except (sweep.WorkerLost, ValueError) as error:
        sys.exit(f"sweep.py: {error}")
    except KeyboardInterrupt:
        raise cli.Interrupted(f"{out} keeps the finished jobs; the same command runs the "
                              "rest") from None
    summary = sweep_summary.summarize(spec, records)
    sweep_summary.write(summary, out)
    failed = len(summary["failed"])
    print(f"wrote {out}" + (f" ({failed} failed jobs, listed in summary.md)" if failed else ""))
    return out


if __name__ == "__main__":
    cli.main_interruptible(main)
