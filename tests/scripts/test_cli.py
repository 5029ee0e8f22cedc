"""scripts/cli.py's progress bars: their totals are the work that will be done, shrinking
as runs end early, not the budget's ceiling."""

import io
import pathlib
import sys
import types

import numpy as np
from tqdm import tqdm

from rl.svic import SVICConfig, evaluation
from rl.svic.policy_files import PolicySet, weights_shape

SCRIPTS = pathlib.Path(__file__).resolve().parents[2] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import cli  # noqa: E402


def test_run_steps_ends_at_the_steps_the_runs_took():
    config = SVICConfig(time_limit=1.0)
    weights = np.random.default_rng(0).normal(0.0, 1.0, weights_shape(config, 2))
    totals = []
    with tqdm(file=io.StringIO()) as bar:
        steps = cli.RunSteps(bar, 50)

        def progress(stepped):
            steps(stepped)
            totals.append(bar.total)
        result = evaluation.evaluate(*PolicySet(config, (0, 1), weights), starts=4,
                                     progress=progress)
        steps.finish()
        assert bar.n == bar.total == result.steps.sum()
    ends = result.steps.ravel()
    assert totals[0] == 8 * 50 and ends.min() < 50    # some start fails early
    # after step i: the steps run so far, and the runs it stepped going on to the limit
    for i, total in enumerate(totals, start=1):
        assert total == np.minimum(ends, i).sum() + (ends >= i).sum() * (50 - i)
    assert totals == sorted(totals, reverse=True) and totals[-1] == ends.sum()


class Experiment:
    """A run of 4 seeds, 10 trials at most each, of which seed 0 stops after 2."""

    @staticmethod
    def run(config, progress):
        for trial in range(1, 3):
            progress(types.SimpleNamespace(seed=0, trial=trial, stopped=trial == 2))
        return "results"

    @staticmethod
    def write(results, out):
        assert results == "results"


def test_run_experiment_names_its_units_and_takes_a_shrinking_total(tmp_path, capsys):
    totals = []

    def ahead(item):
        totals.append(40 - (10 - item.trial) * item.stopped)
        return totals[-1]

    assert cli.run_experiment(Experiment, None, tmp_path, 40, "trial", ahead=ahead) == tmp_path
    err = capsys.readouterr().err
    assert "trials:" in err and "at most" not in err and totals == [40, 32]


def test_a_ceiling_that_the_run_may_stop_short_of_is_named_as_one(tmp_path, capsys):
    cli.run_experiment(Experiment, None, tmp_path, 40, "trial", at_most=True)
    assert "trials (at most):" in capsys.readouterr().err
