"""Watches a controller balance the cart-pole live in a browser, in real time.

    watch.py                                   # the hand-written bang-bang controller
    watch.py --controller runs/track           # a run's kept (b) policy, on its own task
    watch.py --controller runs/svic --seed 3 --kept a    # seed 3's kept (a) policy
    watch.py --controller random --speed 0.5   # random actions at half speed

--controller takes what render_rollout.py's does (`rl.svic.controllers`) and prints
which policy of which file it took; a trained controller runs on its run's own task,
and --task and the task's options, if given, must ask for that task.

Serves MuJoCo Studio's web viewer, to this machine only unless --public, and
prints its URL; trials restart after a failure, as in learning. Runs until
Ctrl-C (or --steps), then stops the viewer and frees its port. From another
machine: ssh -L 8080:127.0.0.1:8080 HOST, then open http://127.0.0.1:8080/.
"""

import sys

import cli
import live
from tasks import checks
from tasks.live_rollout import play


def parser():
    p = cli.Parser(description=__doc__.splitlines()[0])
    cli.add_controller_flags(p)
    cli.add_task_flags(p)
    p.add_argument("--env-seed", type=int, default=0,
                   help="the environment's seed: the trials' initial angles (default: 0)")
    p.add_argument("--speed", type=float, default=1.0,
                   help="times real time, 0.02 s per step at 1 (default: 1)")
    p.add_argument("--steps", type=int, help="stop after this many steps (default: never)")
    live.add_flags(p)
    return p


def main(argv=None):
    p = parser()
    args = p.parse_args(argv)
    try:
        checks.positive_number("--speed", args.speed)
        checks.check_seed("--env-seed", args.env_seed, limit=2**32)
        if args.steps is not None:
            checks.check_count("--steps", args.steps, 0)
    except (TypeError, ValueError) as error:
        p.error(str(error))
    controller = cli.load_controller(p, args)
    task, task_kwargs = cli.task_of(p, args, controller)
    try:
        with live.open_view(p, args) as view:
            trials = play(controller.policy, view, task, {**task_kwargs, "random": args.env_seed},
                          speed=args.speed, steps=args.steps)
        print(f"stopped after {trials} trials")
    except KeyboardInterrupt:
        print("stopped", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(cli.main_interruptible(main))
