"""Renders a cart-pole controller's rollout, off-screen, to an MP4 or a GIF.

    python scripts/render_rollout.py --controller bang-bang --seconds 10 --out out/rollout.mp4
    python scripts/render_rollout.py --controller runs/track --out out/track.mp4
    python scripts/render_rollout.py --controller runs/track/kept.json --kept a --out a.gif

--controller is "bang-bang" (tasks.controllers.BangBang), "random" (uniform random
actions), or a trained SVIC run: its directory (each seed's kept (b) policy, else
kept (a), else its final one), kept.json (--kept b or a to choose), policies.json or
checkpoint.json; the line `controller: ...` says which policy of which file it took
(`rl.svic.controllers`). A trained controller runs on its run's own task; --task and
the task's options, if given, must ask for that task. --seed picks the trained
run's seed and seeds the task's initial state (and random actions); a trial that
ends starts the next. One frame per 0.02 s control step, 50 fps; the tracking camera
follows the cart, an arrow shows the force, the text the trial, time, pole angle and
reward. The GL backend is chosen by `tasks`.
"""

import argparse

import cli
import tasks
from tasks import gl, rendering, video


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
    cli.add_controller_flags(parser, seed_also="; also the initial state's seed (default: 0)")
    cli.add_task_flags(parser)
    parser.add_argument("--seconds", type=float, default=10.0,
                        help="simulated seconds to render (default: 10)")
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
        gl.require()
    except (ValueError, TypeError, RuntimeError) as error:
        parser.error(str(error))
    controller = cli.load_controller(parser, args)
    task, task_kwargs = cli.task_of(parser, args, controller)
    from tqdm import tqdm

    steps = max(1, round(args.seconds * rendering.FPS))
    env = tasks.load("cartpole", task, {**task_kwargs, "random": args.seed or 0})
    try:
        with tqdm(total=steps, unit="frame", leave=False) as bar:
            path = rendering.render(args.out, rendering.rollout(env, controller.policy, steps),
                                    args.width, args.height, args.camera, progress=bar.update)
    except KeyboardInterrupt:
        raise cli.Interrupted(f"{args.out} was not written") from None
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    cli.main_interruptible(main)
