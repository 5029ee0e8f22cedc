"""Figure 1-2 (`rl.experiments.figure_1_2`): SVI's policy stabilization against exploration at
tiny sizes, against the exact optimum, written, and a config that names the field at fault."""

import csv

import numpy as np
import pytest

from rl.experiments import figure_1_2, summary
from rl.experiments.taxicab import solved


FIGURE_1_2 = figure_1_2.Figure12Config(points=2, runs_per_point=3, steps=600, window=100)


@pytest.fixture(scope="module")
def figure_1_2_results():
    chunks = []
    results = figure_1_2.run(FIGURE_1_2, progress=chunks.append)
    assert sum(chunks) == FIGURE_1_2.steps
    return results


def test_figure_1_2_measures_every_run_against_the_optimum(figure_1_2_results):
    results = figure_1_2_results
    _, plan = solved(0.4)
    np.testing.assert_array_equal(results["optimal"], plan.policy)
    np.testing.assert_array_equal(results["exploration"], [0, 0, 0, 1, 1, 1])
    final = np.all(results["final_policy"] == plan.policy, axis=-1)
    np.testing.assert_array_equal(results["final_optimal"], final)
    assert not np.any(results["stable_optimal"] & ~results["stabilized"])
    assert [row["exploration"] for row in results["summary"]] == [0.0, 1.0]


def test_figure_1_2_write(figure_1_2_results, tmp_path):
    assert figure_1_2.write(figure_1_2_results, tmp_path) == tmp_path
    assert {p.name for p in tmp_path.iterdir()} == {"runs.csv", "figure_1_2.png", "summary.json",
                                                    "report.md"}
    rows = summary.read(tmp_path)
    assert len(rows) == 4 and all(r["seeds"] == 6 and r["trials"] is None for r in rows)
    assert rows[0]["claim"].endswith("for ξ < 0.7 the earliest stable policy is optimal")
    report = (tmp_path / "report.md").read_text()
    assert [f"**{r['verdict']}**" in report for r in rows] == [True] * 4
    with open(tmp_path / "runs.csv") as f:
        assert len(list(csv.DictReader(f))) == 6
    assert "The chapter's claims, measured" in (tmp_path / "report.md").read_text()


def test_average_ranks_share_ties():
    np.testing.assert_array_equal(figure_1_2.average_ranks(np.array([3, 1, 3, 2])),
                                  [3.5, 1, 3.5, 2])


@pytest.mark.parametrize("config_type, field, value", [
    (figure_1_2.Figure12Config, "points", 1),
    (figure_1_2.Figure12Config, "discount", 1.0),
    (figure_1_2.Figure12Config, "steps", 10),
])
def test_a_bad_field_is_named(config_type, field, value):
    with pytest.raises(ValueError, match=field):
        config_type(**{field: value})


def test_run_refuses_another_config():
    with pytest.raises(TypeError, match="config must be"):
        figure_1_2.run({"grid": 10})
