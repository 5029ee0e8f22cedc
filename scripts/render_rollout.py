"""Renders a cart-pole controller's rollout, off-screen, to an MP4 or a GIF.

    python scripts/render_rollout.py --controller bang-bang --seconds 10 --out out/rollout.mp4
    python scripts/render_rollout.py --controller runs/svic --seed 3 --out seed3.gif

--controller is "bang-bang" (tasks.controllers.BangBang), "random" (uniform random
actions), or a trained SVIC run: its directory, policies.json or checkpoint.json.
--seed picks the trained run's seed (default: its first) and seeds the task's initial
state (and random actions); a trial that ends starts the next. One frame per 0.02 s
control step, 50 fps; the tracking camera follows the cart, an arrow shows the force,
the text the trial, time, pole angle and reward. The GL backend is chosen by `tasks`.
"""

import argparse

import cli
from rl.svic import controllers
from tasks import cartpole, gl, rendering, video


def camera(text):
    """A camera name, or an index given as an integer."""
    return int(text) if text.strip().lstrip("-").isdigit() else text


def video_out(text):
    """--out's type: a path a video can be written to (`tasks.video.VideoWriter.check`)."""
    try:
        return video.VideoWriter.check(text, 2, 2, rendering.FPS)[0]
    except (TypeError, ValueError) as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def main(argv=None):
    parser = cli.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", default="bang-bang",
                        help=f"{' or '.join(controllers.BUILT_IN)}, or a trained SVIC run "
                             "(directory, policies.json or checkpoint.json); default: bang-bang")
    parser.add_argument("--task", default="balance", choices=sorted(cartpole.SUITE),
                        help="the cart-pole task (default: balance)")
    parser.add_argument("--seconds", type=float, default=10.0,
                        help="simulated seconds to render (default: 10)")
    parser.add_argument("--seed", type=int, default=None,
                        help="the trained run's seed to show and the initial state's seed "
                             "(default: the run's first seed; 0)")
    parser.add_argument("--width", type=int, default=640, help="pixels (default: 640)")
    parser.add_argument("--height", type=int, default=480, help="pixels (default: 480)")
    parser.add_argument("--camera", type=camera, default="tracking",
                        help="tracking (follows the cart), fixed, or a camera index "
                             "(default: tracking)")
    parser.add_argument("--out", type=video_out, default="out/rollout.mp4",
                        help="the video, .mp4 or .gif (default: out/rollout.mp4)")
    args = parser.parse_args(argv)
    try:
        if not args.seconds > 0:
            raise ValueError(f"argument --seconds: must be positive, got {args.seconds:g}")
        video.VideoWriter.check(args.out, args.width, args.height, rendering.FPS)
        rendering.Renderer.check(args.width, args.height, args.camera)
        policy = controllers.load(args.controller, args.seed)
        gl.require()
    except (ValueError, TypeError, RuntimeError) as error:
        parser.error(str(error))
    from tqdm import tqdm

    seed = 0 if args.seed is None else args.seed
    try:
        with tqdm(total=max(1, round(args.seconds * rendering.FPS)), unit="frame",
                  leave=False) as bar:
            path = rendering.render_rollout(args.out, policy, args.task, args.seconds, seed,
                                            args.width, args.height, args.camera,
                                            progress=bar.update)
    except KeyboardInterrupt:
        raise cli.Interrupted(f"{args.out} was not written") from None
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    cli.main_interruptible(main)
