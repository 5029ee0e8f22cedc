"""Times our code against named peers in the same run and prints the ratios.

    python scripts/benchmark.py            # full sizes
    python scripts/benchmark.py --quick    # smaller sizes

Writes `<out>/benchmark.json`: one row per comparison with name, ours, peer,
unit, ratio and target (null for a peer figure with no target). Absolute rates vary from machine to machine and run to
run; the ratios are what to compare.
"""

import importlib
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import tasks  # noqa: E402, F401  (first: it picks the GL backend before dm_control loads)
import cli  # noqa: E402
from rl.common.io import write_json_atomic  # noqa: E402

# the modules of `benchmarks`, each imported when its area runs: together they import
# most of the lab (seconds), which a script that runs one area, or none, need not wait for
AREAS = ("svi", "cartpole", "cmac", "svic", "rendering", "sweep", "watch", "ase_ace", "tune",
         "gym_vector", "sb3_vec_env")


def main(argv=None):
    parser = cli.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="smaller sizes, about two minutes on 2 cores")
    parser.add_argument("--only", choices=sorted(AREAS), action="append",
                        help="run only these areas (repeatable)")
    cli.add_out(parser, "out", help="directory for benchmark.json")
    args = parser.parse_args(argv)

    rows = []
    for name in args.only or AREAS:
        rows.extend(importlib.import_module(f"benchmarks.{name}").compare(quick=args.quick))

    header = f"{'name':58} {'ours':>12} {'peer':>12} {'unit':>14} {'ratio':>8} {'target':>7}"
    print(header)
    print("-" * len(header))
    for row in rows:
        met = "  (below target)" if row.met is False else ""
        target = "—" if row.target is None else f"{row.target:.2f}"
        print(f"{row.name:58} {row.ours:12.4g} {row.peer:12.4g} {row.unit:>14} "
              f"{row.ratio:8.2f} {target:>7}{met}")
    write_json_atomic(args.out / "benchmark.json",
                      {"quick": args.quick, "rows": [row.as_dict() for row in rows]})
    print(f"wrote {args.out / 'benchmark.json'}")


if __name__ == "__main__":
    cli.main_interruptible(main)
