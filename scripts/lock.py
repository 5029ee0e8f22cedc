"""Regenerates the locks from pyproject.toml with uv (what `make lock` runs).

requirements.lock pins every transitive dependency of the project, of its extras and of
its build system at one version with the hashes of every file of that version, resolved
for the one Python that pyproject.toml's requires-python admits, on every platform; `make`
installs exactly it. An extra of `APART` is locked in a file of its own, over the same pins,
and installed by its own make target. The packages of `LEFT_OUT` are in no lock, for the
reasons given there. Each resolution starts from the current lock (`--out`), so every pin
it holds stays and only what pyproject.toml newly asks for is resolved; `--upgrade`
re-resolves everything to the newest releases the index serves. It needs only the
standard library and uv: `make lock` installs uv (requirements-uv.lock) into .venv-uv and
runs this script there.
"""

import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib

import cli

ROOT = pathlib.Path(__file__).resolve().parents[1]
BUILD_SOURCE = "pyproject.toml [build-system]"
# Extras locked apart from requirements.lock: {extra: its lock, beside requirements.lock}.
APART = {"baselines": "requirements-baselines.lock"}
# Packages no lock holds, though a locked package asks for them: {name: why}.
LEFT_OUT = {
    "torch": "stable-baselines3's; PyTorch is installed per platform, as its own "
             "documentation says (`make baselines`), not from a lock of hashes",
    "gym": "mdptoolbox-hiive's, for its gym examples; the benchmark imports only "
           "hiive.mdptoolbox.mdp, which needs numpy and scipy",
    "ipython": "mdptoolbox-hiive's, for its notebooks",
    "networkx": "mdptoolbox-hiive's and torch's, for neither's part the lab uses",
    "pydot": "mdptoolbox-hiive's, for its graphs",
}
# The marker uv gives what an override leaves out: never true, so never installed.
NEVER = "sys_platform == 'never'"


def without_left_out(text):
    """The lock `text` less its entries that only the never-true marker installs."""
    entries = re.split(r"\n(?=\S)", text.strip())
    return "\n".join(entry for entry in entries if NEVER not in entry.split("\n")[0]) + "\n"


def compile_lock(uv, project, extras, out, upgrade, constraints=None):
    """Runs uv pip compile of the project with `extras` into `out` (kept pins from `out`
    or, for a new file, from `constraints`); returns uv's exit status."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        build = tmp / "build-system.in"
        build.write_text("\n".join(project["build-system"]["requires"]) + "\n")
        overrides = tmp / "left-out.txt"
        overrides.write_text("".join(f"{name} ; {NEVER}\n" for name in LEFT_OUT))
        staged = tmp / out.name
        if out.exists():        # uv keeps the pins of an existing output file
            shutil.copyfile(out, staged)
        compiled = subprocess.run(
            [uv, "pip", "compile", "--quiet", str(ROOT / "pyproject.toml"), str(build),
             *(f"--extra={extra}" for extra in extras), "--universal", "--generate-hashes",
             "--override", str(overrides), "--custom-compile-command", "make lock",
             *(["--constraint", str(constraints)] if constraints else []),
             "--output-file", str(staged), *(["--upgrade"] if upgrade else [])], cwd=ROOT)
        if compiled.returncode != 0:
            return compiled.returncode
        text = staged.read_text().replace(f"-r {build}", BUILD_SOURCE)
        text = text.replace(f"--override {overrides}", "")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(without_left_out(text))
    return 0


def main(argv=None):
    parser = cli.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--uv", default="uv", help="the uv executable (default: uv on PATH)")
    parser.add_argument("--out", type=cli.out_file, default=str(ROOT / "requirements.lock"),
                        help="the lock file to write (default: requirements.lock); the locks "
                             "of the extras apart go beside it")
    parser.add_argument("--upgrade", action="store_true",
                        help="re-resolve every pin to the newest release (default: keep the "
                             "pins of the current lock)")
    args = parser.parse_args(argv)
    uv = shutil.which(args.uv)
    if uv is None:
        parser.error(f"argument --uv: no executable {args.uv!r} (a path, or a name on PATH); "
                     "`make lock` installs uv and runs this script with it")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    extras = [extra for extra in project["project"]["optional-dependencies"]
              if extra not in APART]
    targets = [(args.out, extras, None)] + [
        (args.out.with_name(name), [extra], args.out) for extra, name in APART.items()]
    for out, chosen, constraints in targets:
        if compile_lock(uv, project, chosen, out, args.upgrade, constraints) != 0:
            print(f"{parser.prog}: uv pip compile failed for {out.name} (its message above); "
                  f"{out} is unchanged", file=sys.stderr)
            return 1
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(cli.main_interruptible(main))
