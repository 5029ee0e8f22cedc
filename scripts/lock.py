"""Regenerates requirements.lock from pyproject.toml with uv (what `make lock` runs).

The lock pins every transitive dependency of the project, of all its extras and of its
build system at one version with the hashes of every file of that version, resolved
for the one Python that pyproject.toml's requires-python admits, on every platform.
The resolution starts from the current lock (`--out`), so every pin it holds stays and
only what pyproject.toml newly asks for is resolved; `--upgrade` re-resolves everything
to the newest releases the index serves. It needs only the standard library and uv:
`make lock` installs uv (requirements-uv.lock) into .venv-uv and runs this script there.
"""

import pathlib
import shutil
import subprocess
import sys
import tempfile
import tomllib

import cli

ROOT = pathlib.Path(__file__).resolve().parents[1]
BUILD_SOURCE = "pyproject.toml [build-system]"


def main(argv=None):
    parser = cli.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--uv", default="uv", help="the uv executable (default: uv on PATH)")
    parser.add_argument("--out", type=cli.out_file, default=str(ROOT / "requirements.lock"),
                        help="the lock file to write (default: requirements.lock)")
    parser.add_argument("--upgrade", action="store_true",
                        help="re-resolve every pin to the newest release (default: keep the "
                             "pins of the current lock)")
    args = parser.parse_args(argv)
    uv = shutil.which(args.uv)
    if uv is None:
        parser.error(f"argument --uv: no executable {args.uv!r} (a path, or a name on PATH); "
                     "`make lock` installs uv and runs this script with it")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    with tempfile.TemporaryDirectory() as tmp:
        build = pathlib.Path(tmp) / "build-system.in"
        build.write_text("\n".join(project["build-system"]["requires"]) + "\n")
        staged = pathlib.Path(tmp) / "requirements.lock"
        if args.out.exists():       # uv keeps the pins of an existing output file
            shutil.copyfile(args.out, staged)
        compiled = subprocess.run([uv, "pip", "compile", "--quiet", str(ROOT / "pyproject.toml"),
                                   str(build), "--all-extras", "--universal",
                                   "--generate-hashes", "--custom-compile-command", "make lock",
                                   "--output-file", str(staged),
                                   *(["--upgrade"] if args.upgrade else [])], cwd=ROOT)
        if compiled.returncode != 0:
            print(f"{parser.prog}: uv pip compile failed (exit {compiled.returncode}, its "
                  f"message above); {args.out} is unchanged", file=sys.stderr)
            return 1
        text = staged.read_text().replace(f"-r {build}", BUILD_SOURCE)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(cli.main_interruptible(main))
