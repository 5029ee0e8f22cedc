"""The optimal policy against γ (`rl.experiments.planning_table`): at a small grid, against
the exact planners, written, and a config that names the field at fault."""

import csv

import numpy as np
import pytest

from rl.experiments import planning_table, summary
from rl.experiments.taxicab import solved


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
            env, plan = solved((s["low"] + s["high"]) / 2, task)
            assert tuple(plan.policy) == s["policy"] and s["agree"]
            np.testing.assert_allclose(s["values"], plan.values)
    assert len(planning_results["tasks"]["taxicab"]["stretches"]) == 4
    assert planning_results["threshold"] == pytest.approx(0.9, abs=1e-8)
    env, plan = solved(0.4)
    assert planning_results["chapter_policy"] == tuple(env.action_names[u] for u in plan.policy)


def test_planning_write(planning_results, tmp_path):
    assert planning_table.write(planning_results, tmp_path) == tmp_path
    assert {p.name for p in tmp_path.iterdir()} == {"planning.csv", "summary.json", "report.md"}
    rows = summary.read(tmp_path)
    assert [r["verdict"] for r in rows] == ["holds"] * 3
    assert all(r["seeds"] == 0 and r["trials"] is None for r in rows)     # exact
    assert rows[0]["ours"] == "γ = 0.900000"
    with open(tmp_path / "planning.csv") as f:
        rows = list(csv.DictReader(f))
    assert [row["task"] for row in rows] == ["taxicab"] * 4 + ["two_state"] * 2
    report = (tmp_path / "report.md").read_text()
    assert "### `two_state`" in report and "measured: γ =\n0.900000." in report


@pytest.mark.parametrize("config_type, field, value", [
    (planning_table.PlanningTableConfig, "grid", 1),
    (planning_table.PlanningTableConfig, "max_discount", "0.5"),
    (planning_table.PlanningTableConfig, "tolerance", 0.5),
])
def test_a_bad_field_is_named(config_type, field, value):
    with pytest.raises(ValueError, match=field):
        config_type(**{field: value})


def test_run_refuses_another_config():
    with pytest.raises(TypeError, match="config must be"):
        planning_table.run({"grid": 10})
