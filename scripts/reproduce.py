"""Runs the experiments, at their claims' sizes where they fit, and a quick benchmark: out/REPORT.md.

REPORT.md opens with one table of every claim of the chapter and headline of the lab:
the number it is set against (the chapter's, or an anchor such as pole.c's 79
failures), ours with its spread over seeds, and the verdict, joined from the
summary.json each section's run directory holds (`rl.experiments.summary`); out/
summary.json holds the same rows with their section, the run's wall seconds and the
machine. The tabular experiments and the CMAC demonstration run at their defaults;
every SVIC learning result on at least 32 seeds at the trial budget its claim was made
at (`SVIC_SIZES`, `CLAIM_SIZES`), but for what does not fit the 12 minutes the whole
run is meant to take on 2 cores: Figure 1-4's row of the track preset, the study's 29
other variants and its full size, and the kept controllers' full evaluation. The
header names each section below its claims' size with the command that runs it at
that size, and each section's size beside its default; with --only, the sections that
ran and those left out. The benchmark runs at its quick sizes (`--full-benchmark` for
`make benchmark`'s).

Sections run --jobs at a time (2 by default), each in its own process and run
directory under --out, the heaviest first (`CPU_SECONDS`; Figure 1-4, the study and
Barto's comparison run their own 2 workers beside them, so both cores stay busy to the
end); the report joins them in a fixed order whatever order they finish in. The montage
follows Figure 1-4 in the same process and takes seed 0's trial records from it, so
that it does not run the 600 s greedy trial inside its learner again
(`rl.experiments.montage`). The benchmark runs last, alone: its ratios need quiet cores.
"""

import concurrent.futures
import dataclasses
import json
import pathlib
import platform
import re
import resource
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import benchmark  # noqa: E402
import cli  # noqa: E402
import cmac_demo  # noqa: E402
import explicit_model  # noqa: E402
import figure_1_2  # noqa: E402
import planning_table  # noqa: E402

from rl.common import io  # noqa: E402
from rl.runners.pool import spawn_pool  # noqa: E402
from rl.experiments import (barto, ceiling, figure_1_4, kept_controllers, montage,  # noqa: E402
                            reinforcement, summary, svic_study)

# The SVIC experiments at the reproduction's sizes: each learning result on at least
# MIN_SEEDS seeds at the trial budget its claim was made at, where that fits. A learner's
# seeds run in lockstep in one process, so its cost follows its longest seed (a greedy
# trial that balances is 30,000 ticks) and grows slowly with its seed count. Their
# reports name the sizes they ran at; the header names those below their claims' size.
STUDY_VARIANTS = ", ".join((
    "defaults", "ξ 1 (no exploration)", "decay trials τ 10",
    "decay trials τ 10 + trace 0.8 + ẋ ±1.5"))
SVIC_SIZES = {
    # 32 seeds of 64 at the claim's 300 trials, the tuned chapter-a's row beside the
    # chapter's judgement (a), its runs on 2 processes. The track preset's row (judged
    # by 40 greedy trials of 600 s in a row, 1.2 million steps a seed) does not fit
    # (the header names `scripts/figure_1_4.py --tuned chapter-a,track`)
    figure_1_4: figure_1_4.Figure14Config(seeds=32, tuned="chapter-a", workers=2),
    # 4 of the study's 33 variants (the defaults, exploration off and decayed, and the
    # best combination), 8 seeds of 32, 20 trials of 40: `scripts/svic_study.py` runs all
    svic_study: svic_study.StudyConfig(seeds=8, max_trials=20, variants=STUDY_VARIANTS),
    # its defaults: 32 seeds, continuous reinforcement 100 trials, goal 200
    reinforcement: reinforcement.ReinforcementConfig(),
    # seed 0 of Figure 1-4, whose run it reuses
    montage: montage.MontageConfig(seed=0, width=320, height=240, card_seconds=0.8,
                                   head_seconds=2.0, tail_seconds=2.0, gif_seconds=3.0),
    # ASE/ACE beside SVIC (the barto preset over (θ, θ̇, ẋ, x)) and the model's LQR on
    # Barto's task, 32 seeds of 64 at pole.c's 100 trials, MuJoCo's RK4 only (each seed
    # that balances costs 100,000 steps of each learner); both integrations are
    # `scripts/barto.py --integrators rk4,euler`
    barto: barto.BartoConfig(seeds=32),
    # the ceiling: the chapter's 600 s trials under exploration, on 32 seeds of 64, every
    # controller, the survival table solved for its 1000 backups; not again without
    # exploration (there every controller lasts). A 600 s trial is 30,000 periods of a
    # controller whatever the seeds
    ceiling: ceiling.CeilingConfig(seeds=32, exploration_off=False),
    # 32 seeds of 64 learning their 60 trials; each snapshot from 16 unseen starts of 32,
    # for 60 s of 120, every 10 trials after balance instead of every 5
    kept_controllers: kept_controllers.KeptControllersConfig(
        seeds=32, every=10, starts=16, eval_time_limit=60.0),
}
SCRIPTS = {"planning": planning_table, "figure_1_2": figure_1_2,
           "explicit_model": explicit_model, "cmac": cmac_demo}
MODULES = {"figure_1_4": figure_1_4, "svic_study": svic_study,
           "reinforcement": reinforcement, "montage": montage, "barto": barto,
           "ceiling": ceiling, "kept_controllers": kept_controllers}
# The report's order; the names --only takes.
EXPERIMENTS = ("planning", "figure_1_2", "explicit_model", "cmac", "figure_1_4",
               "svic_study", "reinforcement", "montage", "barto", "ceiling",
               "kept_controllers")
# CPU seconds of each section at these sizes, measured in one whole run on 2 cores
# (Figure 1-4, the study and Barto's comparison with their 2 workers'; the montage after
# Figure 1-4): the order in which they start, heaviest first. About 900 s in all, so
# about 8 minutes of the experiments on 2 cores, then the benchmark's 1.5.
CPU_SECONDS = {"planning": 1, "figure_1_2": 11, "explicit_model": 3, "cmac": 36,
               "figure_1_4": 169, "svic_study": 61, "reinforcement": 80, "montage": 14,
               "barto": 305, "ceiling": 117, "kept_controllers": 98}
BENCHMARK = "benchmark"
# Fields that change how a run is spread over processes, not what it computes.
NOT_SIZES = ("workers",)
# The size each section's claims were made at: the seeds at least `MIN_SEEDS` and the
# other fields as given (those of the default the claim names where not given). A
# section below it says so in the header, with the command that runs it at that size.
MIN_SEEDS = 32
CLAIM_SIZES = {
    "figure_1_4": {"max_trials": 300, "tuned": "chapter-a,track"},
    "svic_study": {"max_trials": 40, "variants": ""},
    "reinforcement": {"continuous_trials": 100, "goal_trials": 200},
    "barto": {"max_trials": 100},
    "ceiling": {"controllers": ",".join(ceiling.CONTROLLERS), "table_steps": 1000},
    "kept_controllers": {"max_trials": 60},
}
# The script that runs each section on its own.
SECTION_SCRIPTS = {"figure_1_4": "figure_1_4", "svic_study": "svic_study",
                   "reinforcement": "reinforcement", "montage": "learning_montage",
                   "barto": "barto", "ceiling": "ceiling",
                   "kept_controllers": "kept_controllers"}


# How an empty string field reads in the sizes table.
EMPTY = {"variants": "all", "tuned": "none"}


def _text(field, value):
    if value == "":
        return EMPTY.get(field, '""')
    return f"{value:g}" if isinstance(value, float) else str(value)


def size(name, quick_benchmark=False):
    """(what ran, the default) of section `name`, as report text: the fields of its
    config that differ from the default's, or "its defaults"."""
    if name == BENCHMARK:
        return ("quick sizes (--quick)" if quick_benchmark else "full sizes"), "full sizes"
    if name in SCRIPTS:
        return "its defaults", "its defaults"
    config = SVIC_SIZES[MODULES[name]]
    default = type(config)()
    changed = [f.name for f in dataclasses.fields(config) if f.name not in NOT_SIZES
               and getattr(config, f.name) != getattr(default, f.name)]
    if not changed:
        return "its defaults", "its defaults"
    return tuple(", ".join(f"{field} {_text(field, getattr(c, field))}" for field in changed)
                 for c in (config, default))


def below_claim_size(name):
    """The fields of section `name`'s config below its claim's size (`CLAIM_SIZES`), as
    report text ("seeds 8 (claim: 32)", ...); [] where it is at that size."""
    if name not in CLAIM_SIZES:
        return []
    config = SVIC_SIZES[MODULES[name]]
    short = [f"seeds {config.seeds} (claim: {MIN_SEEDS})"] if config.seeds < MIN_SEEDS else []
    return short + [f"{field} {_text(field, getattr(config, field))} (claim: "
                    f"{_text(field, value)})"
                    for field, value in CLAIM_SIZES[name].items()
                    if getattr(config, field) != value]


def full_size_command(name):
    """The command that runs section `name` at its claim's size: its script with the
    flags of the fields where that size differs from the script's defaults."""
    default = type(SVIC_SIZES[MODULES[name]])()
    wanted = {**({"seeds": MIN_SEEDS} if default.seeds < MIN_SEEDS else {}),
              **CLAIM_SIZES.get(name, {})}
    flags = "".join(f" --{field.replace('_', '-')} {value if value != '' else chr(34) * 2}"
                    for field, value in wanted.items() if getattr(default, field) != value)
    return f"python scripts/{SECTION_SCRIPTS[name]}.py{flags}"


def summary_rows(names, done):
    """The claims table's rows of the sections `names` that ran (`done`: run_job's
    {name: (run directory, ...)}), each with its "section", in the report's order."""
    return [{**row, "section": name} for name in EXPERIMENTS
            if name in names and name in done
            for row in summary.read(done[name][0])]


def _cpu_seconds():
    """CPU seconds of this process and of its children that have ended."""
    own, children = (resource.getrusage(who) for who in
                     (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _run_section(name, out, shared):
    """Runs section `name` into `out`; returns its run directory. `shared` carries
    Figure 1-4's first run (the chapter's track) to the montage in the same process."""
    if name in SCRIPTS:
        return SCRIPTS[name].main(["--out", str(out)])
    module, config = MODULES[name], SVIC_SIZES[MODULES[name]]
    run_dir = io.prepare_run_dir(out, config)
    if module is montage:
        first = shared.get("figure_1_4")
        trained = None if first is None else (first["svic"], first["records"])
        results = montage.run(config, trained=trained)
    else:
        results = module.run(config)
    if module is figure_1_4:
        shared["figure_1_4"] = results["runs"][0]
    return module.write(results, run_dir)


def run_job(names, out):
    """Runs the sections `names`, in order, in this process, each into `out`/name.

    Returns:
      {name: (run directory, wall seconds, CPU seconds)}.
    """
    shared, done = {}, {}
    for name in names:
        start, cpu = time.perf_counter(), _cpu_seconds()
        run_dir = _run_section(name, pathlib.Path(out) / name, shared)
        done[name] = (str(run_dir), time.perf_counter() - start, _cpu_seconds() - cpu)
        print(f"{name}: {done[name][1]:.0f} s ({done[name][2]:.0f} CPU s)", flush=True)
    return done


def jobs(names):
    """The jobs of sections `names`, heaviest first: one per section, but the montage
    after Figure 1-4 in the same job where both run."""
    out = [[name] for name in names if not (name == "montage" and "figure_1_4" in names)]
    if "montage" in names and "figure_1_4" in names:
        out[[job[0] for job in out].index("figure_1_4")].append("montage")
    return sorted(out, key=lambda job: -sum(CPU_SECONDS[name] for name in job))


def run_sections(names, out, workers):
    """Runs the sections `names` on `workers` processes (in this one for 1 worker or
    1 job); returns run_job's {name: (run directory, wall, CPU)} for all of them."""
    planned = jobs(names)
    if workers == 1 or len(planned) == 1:
        return {name: value for job in planned for name, value in run_job(job, out).items()}
    done = {}
    with spawn_pool(min(workers, len(planned))) as pool:
        futures = [pool.submit(run_job, job, out) for job in planned]
        for future in concurrent.futures.as_completed(futures):
            done.update(future.result())
    return done


def section_text(name, run_dir):
    """The section's report.md, its links pointing into its run directory from out/."""
    return re.sub(r"(!?\[[^\]]*\])\(([^/)]+)\)", rf"\1({name}/\2)",
                  (pathlib.Path(run_dir) / "report.md").read_text())


def benchmark_row(row):
    """One comparison as a table row; a peer figure with no target reads "—" for its
    target and whether it is met."""
    target, met = (("—", "—") if row["target"] is None else
                   (f"≥ {row['target']:g}", "yes" if row["ratio"] >= row["target"] else "no"))
    return (f"| {row['name']} | {row['ours']:.4g} | {row['peer']:.4g} | {row['unit']} "
            f"| {row['ratio']:.2f} | {target} | {met} |")


def benchmark_section(path):
    lines = "\n".join(benchmark_row(r) for r in json.loads(path.read_text())["rows"])
    return f"""## Benchmark

`scripts/benchmark.py`: our code against a named peer in the same run; rates vary between
machines and runs, the ratios are what to compare. A peer figure with no target (—) is
there to compare with, not to beat: the vector env is held to the physics bound, MuJoCo's
own loop of the same model.

| comparison | ours | peer | unit | ratio | target | met |
|---|---|---|---|---|---|---|
{lines}
"""


TITLE = "# RL Control Lab: reproduction report"


def _minutes(seconds):
    return f"{int(seconds // 60)} min {seconds % 60:.0f} s" if seconds >= 60 else f"{seconds:.0f} s"


def header(names, timings, wall, workers, quick_benchmark=False):
    """REPORT.md's header: what ran, at what size against its default, and how long."""
    left_out = [name for name in (*EXPERIMENTS, BENCHMARK) if name not in names]
    experiments = [name for name in names if name != BENCHMARK]
    if left_out:
        ran = (f"`scripts/reproduce.py --only` ran only {', '.join(names)}; left out: "
               f"{', '.join(left_out)}. This is not the whole reproduction.")
    else:
        ran = ("`scripts/reproduce.py` (what `make reproduce` runs) ran every experiment of "
               "the lab and the benchmark.")
    side_by_side = min(workers, len(jobs(experiments)))
    how = ("" if not experiments else f"{side_by_side} sections at a time" if side_by_side > 1
           else "one section at a time")
    if BENCHMARK in names:
        how += ", then the benchmark alone" if how else "the benchmark alone"
    sizes = {name: size(name, quick_benchmark) for name in names}
    smaller = [name for name in names if sizes[name][0] != sizes[name][1]]
    note = (f" {', '.join(smaller)} ran smaller than {'its' if len(smaller) == 1 else 'their'} "
            f"defaults, to keep the run short; the table names the fields that differ."
            if smaller else " Every section ran at its defaults.")
    short = {name: below_claim_size(name) for name in names}
    claim = {name: "—" if name not in CLAIM_SIZES else "no" if short[name] else "yes"
             for name in names}
    rows = "\n".join(f"| {name} | {sizes[name][0]} | {sizes[name][1]} | {claim[name]} "
                     f"| {timings[name][0]:.0f} s | {timings[name][1]:.0f} s |" for name in names)
    below = [name for name in names if short[name]]
    claims = ("Not at its claims' size (seeds at least "
              f"{MIN_SEEDS}, the claim's trial budget and settings), to fit the run's time:\n\n"
              + "\n".join(f"- {name}: {', '.join(short[name])}; `{full_size_command(name)}` "
                          "runs it at full size." for name in below)
              if below else f"Every learning result ran at its claim's size (seeds at least "
              f"{MIN_SEEDS}, the claim's trial budget and settings).")
    return f"""{ran} It took {_minutes(wall)}, {how} (Python {platform.python_version()},
{platform.machine()}).{note}

{claims}

| section | ran at | default | at its claim's size | wall | CPU |
|---|---|---|---|---|---|
{rows}

Each section's files are in the directory named in its figure links.
"""


def main(argv=None):
    parser = cli.Parser(description=__doc__.splitlines()[0])
    cli.add_out(parser, "out", help="output directory")
    parser.add_argument("--only", choices=[*EXPERIMENTS, BENCHMARK], action="append",
                        help="run only these sections (repeatable); the report says which ran")
    parser.add_argument("--jobs", type=int, default=2,
                        help="sections run side by side, each in its own process (default: 2)")
    parser.add_argument("--full-benchmark", action="store_true",
                        help="run the benchmark at its full sizes, as `make benchmark` does "
                             "(default: its quick sizes, --quick)")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"argument --jobs: must be at least 1, got {args.jobs}")
    names = [name for name in [*EXPERIMENTS, BENCHMARK] if not args.only or name in args.only]
    start = time.perf_counter()
    try:
        done = run_sections([name for name in names if name != BENCHMARK], args.out, args.jobs)
    except KeyboardInterrupt:
        raise cli.Interrupted(f"{args.out} keeps the sections that finished; REPORT.md was "
                              "not written") from None
    timings = {name: value[1:] for name, value in done.items()}
    sections = [section_text(name, done[name][0]) for name in EXPERIMENTS if name in done]
    if BENCHMARK in names:
        bench, cpu = time.perf_counter(), _cpu_seconds()
        benchmark.main(["--out", str(args.out)] + ([] if args.full_benchmark else ["--quick"]))
        timings[BENCHMARK] = (time.perf_counter() - bench, _cpu_seconds() - cpu)
        sections.append(benchmark_section(args.out / "benchmark.json"))
    wall = time.perf_counter() - start
    rows = summary_rows(names, done)
    io.write_json_atomic(args.out / summary.FILE, {
        "rows": rows, "wall_seconds": round(wall, 1), "python": platform.python_version(),
        "machine": platform.machine()})
    text = header(names, timings, wall, args.jobs, not args.full_benchmark)
    path = io.write_text_atomic(args.out / "REPORT.md", "\n".join([
        TITLE, "", summary.table(rows), "", text, *sections]))
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    cli.main_interruptible(main)
