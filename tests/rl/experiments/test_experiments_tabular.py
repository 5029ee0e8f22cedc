"""The taxicab experiments as library code: run at tiny sizes against the exact planners,
write, and configs that name the field at fault."""

import csv

import numpy as np
import pytest

import tasks
from rl.tabular import planning
from rl.experiments import explicit_model, figure_1_2, markdown, planning_table


def exact(discount, task="taxicab"):
    env = tasks.load("howard", task)
    return env, planning.policy_iteration(env.transitions, env.rewards, discount, env.available)


# -- planning table ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def planning_results():
    done = []
    results = planning_table.run(planning_table.PlanningTableConfig(grid=40), progress=done.append)
    assert done == list(planning_table.TASKS)
    return results


def test_planning_stretches_cover_the_grid_with_the_exact_policies(planning_results):
    for task, entry in planning_results["tasks"].items():
        stretches = entry["stretches"]
        assert stretches[0]["low"] == 0.0 and stretches[-1]["high"] == 0.999
        for before, after in zip(stretches, stretches[1:]):
            assert before["high"] == after["low"] and before["policy"] != after["policy"]
        for s in stretches:
            env, plan = exact((s["low"] + s["high"]) / 2, task)
            assert tuple(plan.policy) == s["policy"] and s["agree"]
            np.testing.assert_allclose(s["values"], plan.values)
    assert len(planning_results["tasks"]["taxicab"]["stretches"]) == 4
    assert planning_results["threshold"] == pytest.approx(0.9, abs=1e-8)
    env, plan = exact(0.4)
    assert planning_results["chapter_policy"] == tuple(env.action_names[u] for u in plan.policy)


def test_planning_write(planning_results, tmp_path):
    assert planning_table.write(planning_results, tmp_path) == tmp_path
    assert {p.name for p in tmp_path.iterdir()} == {"planning.csv", "report.md"}
    with open(tmp_path / "planning.csv") as f:
        rows = list(csv.DictReader(f))
    assert [row["task"] for row in rows] == ["taxicab"] * 4 + ["two_state"] * 2
    report = (tmp_path / "report.md").read_text()
    assert "### `two_state`" in report and "measured: γ =\n0.900000." in report


# -- Figure 1-2 --------------------------------------------------------------------------


FIGURE_1_2 = figure_1_2.Figure12Config(points=2, runs_per_point=3, steps=600, window=100)


@pytest.fixture(scope="module")
def figure_1_2_results():
    chunks = []
    results = figure_1_2.run(FIGURE_1_2, progress=chunks.append)
    assert sum(chunks) == FIGURE_1_2.steps
    return results


def test_figure_1_2_measures_every_run_against_the_optimum(figure_1_2_results):
    results = figure_1_2_results
    _, plan = exact(0.4)
    np.testing.assert_array_equal(results["optimal"], plan.policy)
    np.testing.assert_array_equal(results["exploration"], [0, 0, 0, 1, 1, 1])
    final = np.all(results["final_policy"] == plan.policy, axis=-1)
    np.testing.assert_array_equal(results["final_optimal"], final)
    assert not np.any(results["stable_optimal"] & ~results["stabilized"])
    assert [row["exploration"] for row in results["summary"]] == [0.0, 1.0]


def test_figure_1_2_write(figure_1_2_results, tmp_path):
    assert figure_1_2.write(figure_1_2_results, tmp_path) == tmp_path
    assert {p.name for p in tmp_path.iterdir()} == {"runs.csv", "figure_1_2.png", "report.md"}
    with open(tmp_path / "runs.csv") as f:
        assert len(list(csv.DictReader(f))) == 6
    assert "The chapter's claims, measured" in (tmp_path / "report.md").read_text()


def test_average_ranks_share_ties():
    np.testing.assert_array_equal(figure_1_2.average_ranks(np.array([3, 1, 3, 2])),
                                  [3.5, 1, 3.5, 2])


# -- explicit model ----------------------------------------------------------------------


EXPLICIT = explicit_model.ExplicitModelConfig(runs=3, steps=400, checkpoints=3)


@pytest.fixture(scope="module")
def explicit_results():
    done = []
    results = explicit_model.run(EXPLICIT, progress=done.append)
    assert done == list(results["checkpoints"]) == [10, 63, 400]
    return results


def test_explicit_model_losses_are_against_the_optimum(explicit_results):
    for name in ("svi", "model"):
        loss = explicit_results["curves"][f"{name}_loss"]
        optimal = explicit_results["curves"][f"{name}_optimal"]
        assert loss.shape == optimal.shape == (3, EXPLICIT.runs)
        assert np.all(loss >= -1e-9)                  # nothing beats V*
        np.testing.assert_allclose(loss[optimal], 0, atol=1e-9)
        assert np.all(loss[~optimal] > 0)


def test_explicit_model_write(explicit_results, tmp_path):
    assert explicit_model.write(explicit_results, tmp_path) == tmp_path
    assert {p.name for p in tmp_path.iterdir()} == {"curves.csv", "explicit_model.png",
                                                    "report.md"}
    with open(tmp_path / "curves.csv") as f:
        assert [int(row["transitions"]) for row in csv.DictReader(f)] == [10, 63, 400]
    assert "## Explicit model against SVI" in (tmp_path / "report.md").read_text()


# -- configs and the shared table --------------------------------------------------------


@pytest.mark.parametrize("config_type, field, value", [
    (planning_table.PlanningTableConfig, "grid", 1),
    (planning_table.PlanningTableConfig, "max_discount", "0.5"),
    (planning_table.PlanningTableConfig, "tolerance", 0.5),
    (figure_1_2.Figure12Config, "points", 1),
    (figure_1_2.Figure12Config, "discount", 1.0),
    (figure_1_2.Figure12Config, "steps", 10),
    (explicit_model.ExplicitModelConfig, "greedy_probability", 1.5),
    (explicit_model.ExplicitModelConfig, "checkpoints", 1),
    (explicit_model.ExplicitModelConfig, "seed", -1),
])
def test_a_bad_field_is_named(config_type, field, value):
    with pytest.raises(ValueError, match=field):
        config_type(**{field: value})


@pytest.mark.parametrize("module", [planning_table, figure_1_2, explicit_model])
def test_run_refuses_another_config(module):
    with pytest.raises(TypeError, match="config must be"):
        module.run({"grid": 10})


def test_markdown_table():
    assert markdown.table(["a", "b"], [[1, "x"]]) == "| a | b |\n|---|---|\n| 1 | x |"
    assert markdown.table(["a", "b"], [], align="lr") == "| a | b |\n| --- | ---: |"
    with pytest.raises(ValueError, match="align"):
        markdown.table(["a"], [], align="c")
    with pytest.raises(ValueError, match="cells"):
        markdown.table(["a", "b"], [[1]])
