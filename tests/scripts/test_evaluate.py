"""scripts/evaluate.py: a trained controller from unseen starts, the policy it took named,
the share printed and written, its progress bar counting the steps that run."""

import json
import pathlib
import re
import sys

import numpy as np
import pytest

from rl.experiments import training
from rl.svic import SVICConfig, evaluation
from rl.svic.policy_files import KeptPolicies

SCRIPTS = pathlib.Path(__file__).resolve().parents[2] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import evaluate  # noqa: E402
from script_helpers import run_main  # noqa: E402


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("run")
    learner, log = training.start(run_dir, SVICConfig(max_trials=6, time_limit=0.5), [4, 7])
    training.train(run_dir, learner, log)
    return run_dir


def test_help():
    result = run_main(evaluate.main, ["--help"])
    assert result.returncode == 0 and "--kept {b,a}" in result.stdout


@pytest.mark.parametrize("which", ["dir", "kept"])
def test_a_run_and_its_kept_json_are_judged_from_unseen_starts(run_dir, tmp_path, which):
    source = run_dir if which == "dir" else run_dir / "kept.json"
    out = tmp_path / "judged.json"
    result = run_main(evaluate.main, ["--controller", str(source), "--seed", "7", "--starts",
                                      "6", "--time-limit", "1", "--out", str(out)])
    assert result.returncode == 0, result.stderr
    kept = KeptPolicies.load(run_dir / "kept.json")
    lines = result.stdout.splitlines()
    assert lines[0] == (f"controller: seed 7's kept (b) policy from {run_dir / 'kept.json'} "
                        f"(kept at trial {kept.trial('greedy', 7)})")
    expected = evaluation.evaluate(*kept.policy_set("greedy"), starts=6, time_limit=1.0)
    lasted = int(expected.balanced[1].sum())
    assert lines[1].startswith(f"lasts 1 s from {lasted} of 6 unseen starts "
                               f"({lasted / 6:.0%}; a kept controller should from 95%)")
    written = json.loads(out.read_text())
    assert written["share"] == expected.share[1] and written["lasted"] == lasted
    assert written["seed"] == 7 and written["task_kwargs"]["time_limit"] == 1.0
    # the bar's total ends at the steps the starts ran, not starts × the limit's steps
    totals = re.findall(r"(\d+)/(\d+) \[", result.stderr)
    assert totals[-1] == (str(expected.steps[1].sum()),) * 2
    assert int(totals[0][1]) == 6 * 50 > int(totals[-1][1]) or lasted == 6


def test_kept_a_on_request(run_dir):
    result = run_main(evaluate.main, ["--controller", str(run_dir), "--kept", "a",
                                      "--starts", "2"])
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("controller: seed 4's kept (a) policy from ")


@pytest.mark.parametrize("argv, words", [
    (["--controller", "bang-bang"], ["bang-bang is built in"]),
    (["--controller", "{run}", "--starts", "0"], ["--starts"]),
    (["--controller", "{run}", "--time-limit", "inf"], ["--time-limit"]),
    (["--controller", "{run}", "--seed", "5"], ["seed 5", "[4, 7]"]),
    (["--controller", "{run}", "--out", "e.csv"], ["--out", "must end in .json"]),
    ([], ["--controller"]),
])
def test_errors_are_one_line(run_dir, argv, words):
    result = run_main(evaluate.main, [a.replace("{run}", str(run_dir)) for a in argv])
    assert result.returncode == 2 and len(result.stderr.splitlines()) == 1, result.stderr
    assert all(word in result.stderr for word in words), result.stderr
    assert result.stdout == ""


def test_the_share_is_the_evaluations(run_dir):
    """The script's policy is the library's: the same steps from the same starts."""
    kept = KeptPolicies.load(run_dir / "kept.json")
    share = evaluate.main(["--controller", str(run_dir), "--starts", "3", "--time-limit",
                           "0.4"])
    expected = evaluation.evaluate(*kept.policy_set("greedy"), starts=3, time_limit=0.4)
    np.testing.assert_equal(share, expected.share[0])
