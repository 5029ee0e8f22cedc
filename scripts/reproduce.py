"""Runs every experiment of the lab with its defaults and writes out/REPORT.md.

Each experiment writes its own run directory under --out (figures, CSV,
config.json, report.md); the report joins their sections with the benchmark.
"""

import json
import pathlib
import platform
import re
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import benchmark  # noqa: E402
import cli  # noqa: E402
import cmac_demo  # noqa: E402
import explicit_model  # noqa: E402
import figure_1_2  # noqa: E402
import planning_table  # noqa: E402

from rl import io  # noqa: E402
from rl.experiments import barto, figure_1_4, montage, reinforcement, svic_study  # noqa: E402

# The SVIC experiments at the reproduction's sizes: the 64-seed figure with 60 trials
# per seed instead of 300 (the greedy judgement's third quartile is 39), the 32-seed
# study with 30 instead of 40, continuous reinforcement with 60 instead of 100. Measured
# on 2 cores: 324 s together (503 s with other jobs on the cores), the study most of it.
# Their reports name the budget.
SVIC_SIZES = {
    figure_1_4: figure_1_4.Figure14Config(max_trials=60),
    svic_study: svic_study.StudyConfig(max_trials=30),
    reinforcement: reinforcement.ReinforcementConfig(continuous_trials=60),
    # seed 0 of Figure 1-4: 5 failures, then a greedy trial balances; about 30 s at 320×240
    montage: montage.MontageConfig(seed=0, width=320, height=240, card_seconds=0.8,
                                   head_seconds=2.0, tail_seconds=2.0, gif_seconds=3.0),
    # ASE/ACE beside SVIC on Barto's task, 64 seeds, MuJoCo's RK4 only, 50 trials per
    # seed instead of pole.c's 100 (the cost is the 100,000-step trials and the long
    # failed ones; each seed's first 50 trials are those of the 100-trial run); the
    # 100-trial run on both integrations is `scripts/barto.py --integrators rk4,euler`.
    # Measured at this size on 2 nearly idle cores: 117 s (ASE/ACE 106 s beside SVIC 16 s +
    # 97 s); 100 trials would take about 300 s (ASE/ACE's 12.4 million steps, 4.4 here).
    barto: barto.BartoConfig(max_trials=50),
}


def experiment(module):
    """`module`'s run and write at its reproduction size, as a `main(["--out", dir])`."""
    def main(argv):
        out = io.prepare_run_dir(argv[argv.index("--out") + 1], SVIC_SIZES[module])
        return module.write(module.run(SVIC_SIZES[module]), out)
    return main


EXPERIMENTS = {
    "planning": planning_table.main,
    "figure_1_2": figure_1_2.main,
    "explicit_model": explicit_model.main,
    "cmac": cmac_demo.main,
    "figure_1_4": experiment(figure_1_4),
    "svic_study": experiment(svic_study),
    "reinforcement": experiment(reinforcement),
    "montage": experiment(montage),
    "barto": experiment(barto),
}


def benchmark_section(path):
    rows = json.loads(path.read_text())["rows"]
    lines = "\n".join(
        f"| {r['name']} | {r['ours']:.4g} | {r['peer']:.4g} | {r['unit']} | {r['ratio']:.2f} "
        f"| ≥ {r['target']:g} | {'yes' if r['ratio'] >= r['target'] else 'no'} |" for r in rows)
    return f"""## Benchmark

`scripts/benchmark.py`: our code against a named peer in the same run; rates vary between
machines and runs, the ratios are what to compare.

| comparison | ours | peer | unit | ratio | target | met |
|---|---|---|---|---|---|---|
{lines}
"""


def main(argv=None):
    parser = cli.Parser(description=__doc__.splitlines()[0])
    cli.add_out(parser, "out", help="output directory")
    parser.add_argument("--only", choices=sorted(EXPERIMENTS), action="append",
                        help="run only these experiments (repeatable)")
    parser.add_argument("--quick-benchmark", action="store_true",
                        help="run the benchmark at its quick sizes")
    args = parser.parse_args(argv)
    sections, timings = [], []
    for name in args.only or EXPERIMENTS:
        start = time.perf_counter()
        run_dir = EXPERIMENTS[name](["--out", str(args.out / name)])
        timings.append(f"{name} {time.perf_counter() - start:.0f} s")
        # The section links its files beside it; from out/ they are in its run directory.
        sections.append(re.sub(r"(!?\[[^\]]*\])\(([^/)]+)\)", rf"\1({name}/\2)",
                               (run_dir / "report.md").read_text()))
    benchmark.main(["--out", str(args.out)] + (["--quick"] if args.quick_benchmark else []))
    sections.append(benchmark_section(args.out / "benchmark.json"))
    header = f"""# RL Control Lab: reproduction report

Every experiment of the lab, run by `make reproduce` with its defaults (Python
{platform.python_version()}, {platform.machine()}); each section's files are in the directory
named in its figure links. Times: {", ".join(timings)}.
"""
    path = io.write_text_atomic(args.out / "REPORT.md", "\n".join([header, *sections]))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
