"""Judges a trained controller from unseen starts: the share of them it lasts the time limit.

    python scripts/evaluate.py --controller runs/track                   # its kept (b) policy
    python scripts/evaluate.py --controller runs/track/kept.json --kept a --seed 1
    python scripts/evaluate.py --controller runs/track --starts 100 --time-limit 120 --out e.json

--controller takes a training run as render_rollout.py and watch.py do
(`rl.svic.controllers`: a run directory is each seed's kept (b) policy, else kept
(a), else its final one) and prints which policy of which file it took. That policy
runs on its run's own task from --starts unseen starts of its seed (`rl.svic.evaluation`:
the starts train_svic.py --evaluate uses, none it learned or was judged on), each
until it fails or lasts --time-limit s; the share that lasted is printed beside the
target a kept controller should reach, and --out writes it as JSON too.
"""

import argparse
import math

import cli
from rl.common import io
from rl.svic import evaluation


def json_out(text):
    """--out's type: a .json file that can be written."""
    path = cli.out_file(text)
    if path.suffix != ".json":
        raise argparse.ArgumentTypeError(f"{path} must end in .json")
    return path


def main(argv=None):
    parser = cli.Parser(description=__doc__.splitlines()[0])
    cli.add_controller_flags(parser, trained=True)
    parser.add_argument("--starts", type=int, default=100,
                        help="unseen starts to run it from (default: 100)")
    parser.add_argument("--time-limit", type=float,
                        help="s it must last from a start (default: its run's time_limit)")
    parser.add_argument("--out", type=json_out,
                        help="also write the result to this .json file (default: print only)")
    args = parser.parse_args(argv)
    if args.starts < 1:
        parser.error(f"argument --starts: must be at least 1, got {args.starts}")
    if args.time_limit is not None and not 0 < args.time_limit < math.inf:
        parser.error(f"argument --time-limit: must be positive and finite, "
                     f"got {args.time_limit:g}")
    controller = cli.load_controller(parser, args, trained=True)
    config, (seed,), _ = controller.policies
    limit = config.time_limit if args.time_limit is None else args.time_limit
    try:
        with cli.run_steps_bar(limit) as steps:
            result = evaluation.evaluate(*controller.policies, starts=args.starts,
                                         time_limit=limit, progress=steps)
    except KeyboardInterrupt:
        raise cli.Interrupted("nothing was written" if args.out else "") from None
    lasted, share = int(result.balanced.sum()), float(result.share[0])
    print(f"lasts {limit:g} s from {lasted} of {args.starts} unseen starts ({share:.0%}; a kept "
          f"controller should from {evaluation.TARGET_SHARE:.0%}); mean "
          f"{result.seconds.mean():.3g} s")
    if args.out:
        io.write_json_atomic(args.out, {
            "controller": str(args.controller), "taken": controller.taken, "seed": seed,
            "task": config.task, "task_kwargs": {**config.task_kwargs(), "time_limit": limit},
            "starts": args.starts, "lasted": lasted, "share": share,
            "mean_s": round(float(result.seconds.mean()), 3),
            "target_share": evaluation.TARGET_SHARE})
        print(f"wrote {args.out}")
    return share


if __name__ == "__main__":
    cli.main_interruptible(main)
