"""A script's `main` run in this process as its shell command would run: the exit status,
stdout and stderr, without the second or two a new interpreter spends on its imports."""

import contextlib
import io
import subprocess


def run_main(main, argv):
    """`main(argv)` with stdout and stderr captured: a `subprocess.CompletedProcess`
    whose returncode is what `sys.exit` would make of the outcome (a falsy return 0, a
    string exit its text on stderr and 1)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main(list(argv))
            code = 0
        except SystemExit as exit_:
            code = exit_.code
            if code is None:
                code = 0
            elif not isinstance(code, int):
                print(code, file=err)
                code = 1
    return subprocess.CompletedProcess(list(argv), code, out.getvalue(), err.getvalue())
