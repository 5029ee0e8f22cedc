"""A script's `main` run in this process as its shell command would run: the exit status,
stdout and stderr, without the second or two a new interpreter spends on its imports."""

import contextlib
import io
import subprocess


def run_main(main, argv, falsy_fails=False):
    """`main(argv)` with stdout and stderr captured: a `subprocess.CompletedProcess`
    whose returncode is what `sys.exit` would make of the outcome (a return 0, or with
    `falsy_fails` a falsy return 1, as train_svic.py's `__main__`; a string exit its
    text on stderr and 1)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            returned = main(list(argv))
            code = 1 if falsy_fails and not returned else 0
        except SystemExit as exit_:
            code = exit_.code
            if code is None:
                code = 0
            elif not isinstance(code, int):
                print(code, file=err)
                code = 1
    return subprocess.CompletedProcess(list(argv), code, out.getvalue(), err.getvalue())
