"""requirements.lock pins exactly what pyproject.toml asks for, and is what is installed."""

import collections
import importlib.metadata
import os
import pathlib
import re
import subprocess
import sys
import tomllib

import pytest
from packaging.markers import Marker
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import lock  # noqa: E402

PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
LOCK_TEXT = (ROOT / "requirements.lock").read_text()
# The sources that name a direct requirement in uv's "# via" annotations.
DIRECT_SOURCES = {"rl-control-lab (pyproject.toml)", "pyproject.toml [build-system]"}

Entry = collections.namedtuple("Entry", "name version marker hashes sources")


def parse_lock(text):
    """The lock's entries: name, version, marker, hashes and the "via" sources of each."""
    entries = []
    for block in re.split(r"\n(?=\S)", text.strip()):
        if block.startswith("#"):
            continue
        head = re.match(r"([A-Za-z0-9._-]+)==(\S+)(?: ; ([^\\]+))? \\", block)
        assert head, f"unpinned or malformed lock entry: {block.splitlines()[0]!r}"
        via = re.findall(r"^\s+#\s+(?:via )?(\S.*)$", block, re.M)
        entries.append(Entry(canonicalize_name(head[1]), head[2],
                             Marker(head[3]) if head[3] else None,
                             re.findall(r"--hash=sha256:([0-9a-f]{64})", block),
                             {v.strip() for v in via if v.strip() != "via"}))
    return entries


LOCK = parse_lock(LOCK_TEXT)
APART = {extra: parse_lock((ROOT / name).read_text()) for extra, name in lock.APART.items()}


def applies(entry):
    return entry.marker is None or entry.marker.evaluate()


def project_requirements():
    """Every requirement of requirements.lock's: runtime, every extra not locked apart, the
    build system."""
    lines = [*PROJECT["project"]["dependencies"], *PROJECT["build-system"]["requires"]]
    for extra, requirements in PROJECT["project"]["optional-dependencies"].items():
        if extra not in lock.APART:
            lines += requirements
    return [Requirement(line) for line in lines]


def test_every_entry_is_pinned_with_hashes():
    assert len(LOCK) > 10
    for entry in LOCK:
        assert entry.hashes, f"{entry.name} has no hashes"


def test_lock_and_pyproject_name_the_same_direct_dependencies():
    stated = {canonicalize_name(r.name) for r in project_requirements()}
    locked_direct = {e.name for e in LOCK if e.sources & DIRECT_SOURCES}
    assert stated - {e.name for e in LOCK} == set(), "in pyproject.toml, not locked: make lock"
    assert locked_direct == stated, (
        f"only in pyproject.toml: {sorted(stated - locked_direct)}; "
        f"only in the lock: {sorted(locked_direct - stated)}; run make lock")


def test_locked_versions_satisfy_pyproject():
    for requirement in project_requirements():
        for entry in LOCK:
            if entry.name == canonicalize_name(requirement.name) and applies(entry):
                assert requirement.specifier.contains(entry.version, prereleases=True), (
                    f"{entry.name}=={entry.version} does not satisfy {requirement}: make lock")


def test_one_version_of_each_package_applies_here():
    names = [e.name for e in LOCK if applies(e)]
    assert len(names) == len(set(names))


@pytest.mark.skipif(os.environ.get("RL_LAB_LATEST") == "1",
                    reason="make test-latest installs the newest releases, not the lock")
def test_installed_environment_is_the_lock():
    wrong = {}
    for entry in filter(applies, LOCK):
        try:
            installed = importlib.metadata.version(entry.name)
        except importlib.metadata.PackageNotFoundError:
            installed = None
        if installed is None or canonicalize_name(installed) != canonicalize_name(entry.version):
            wrong[entry.name] = (entry.version, installed)
    assert not wrong, f"locked vs installed: {wrong}; run make test to reinstall the lock"


def test_no_lock_holds_what_is_left_out():
    for entries in (LOCK, *APART.values()):
        assert {e.name for e in entries} & set(lock.LEFT_OUT) == set()


@pytest.mark.parametrize("extra", sorted(lock.APART))
def test_an_extra_locked_apart_is_pinned_over_the_same_pins(extra):
    entries = APART[extra]
    assert entries and all(entry.hashes for entry in entries)
    main = {(e.name, e.marker and str(e.marker)): e.version for e in LOCK}
    differ = [e.name for e in entries
              if main.get((e.name, e.marker and str(e.marker)), e.version) != e.version]
    assert differ == [], f"{lock.APART[extra]} pins these apart from requirements.lock: make lock"
    for line in PROJECT["project"]["optional-dependencies"][extra]:
        requirement = Requirement(line)
        versions = [e.version for e in entries if e.name == canonicalize_name(requirement.name)]
        assert versions and all(requirement.specifier.contains(v) for v in versions), line
    assert {e.name for e in entries if e.sources & DIRECT_SOURCES} >= {
        canonicalize_name(Requirement(line).name)
        for line in PROJECT["project"]["optional-dependencies"][extra]}


def test_the_left_out_marker_drops_whole_entries():
    text = ("a==1 \\\n    --hash=sha256:x\n    # via b\n"
            "gym==0.26 ; sys_platform == 'never' \\\n    --hash=sha256:y\n"
            "c==2 ; python_full_version < '3.12' and sys_platform == 'never' \\\n"
            "    --hash=sha256:z\n")
    assert lock.without_left_out(text) == "a==1 \\\n    --hash=sha256:x\n    # via b\n"


def test_lock_without_uv_says_make_lock_provides_it(tmp_path):
    """lock.py in a bare environment (no site-packages, as `make lock`'s .venv-uv has
    none of the project's) and no uv on PATH: one line, exit 2, nothing written."""
    out = tmp_path / "requirements.lock"
    env = {key: value for key, value in os.environ.items() if key != "PYTHONPATH"}
    result = subprocess.run([sys.executable, "-S", str(ROOT / "scripts" / "lock.py"),
                             "--out", str(out)], capture_output=True, text=True, timeout=60,
                            env={**env, "PATH": str(tmp_path)})
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    assert len(result.stderr.splitlines()) == 1 and "make lock" in result.stderr
    assert "--uv" in result.stderr and not out.exists()
