"""The flags of the scripts that serve a live view (watch.py, train_svic.py --watch)."""

import argparse
import sys

from tasks.live_process import ViewProcess
from tasks.live_view import DEFAULT_PORT, check_port


def port(text):
    """--port's type: an integer in [1, 65535]."""
    try:
        return check_port(int(text))
    except ValueError as error:
        message = str(error) if text.strip().lstrip("+-").isdigit() else \
            f"port must be an integer in [1, 65535], got {text!r}"
        raise argparse.ArgumentTypeError(message) from None


def add_flags(parser):
    parser.add_argument("--port", type=port,
                        help=f"the viewer's port (default: {DEFAULT_PORT}, or the next "
                             "free one when it is taken)")
    parser.add_argument("--public", action="store_true",
                        help="accept connections from other machines (no authentication); "
                             "by default only this machine can connect")


def open_view(parser, args):
    """The view (a `ViewProcess`) the flags ask for, its URL printed; a port that cannot be
    served exits through `parser.error` (one line, status 2)."""
    try:
        view = ViewProcess(port=args.port, public=args.public)
    except ValueError as error:
        parser.error(f"argument --port: {error}")
    if args.public:
        print(f"warning: --public: the viewer has no authentication; anyone who can "
              f"reach port {view.port} of this machine can watch and use it",
              file=sys.stderr, flush=True)
    print(f"watching at {view.url} (Ctrl-C to stop)", flush=True)
    return view
