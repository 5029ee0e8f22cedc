"""The explicit-model controller on Barto's task and the chapter's (`rl.experiments.model_control`,
scripts/model_control.py): sweep rows, the experiment's checks, and the script."""

import pathlib

import pytest

from rl.model_control import ModelControlConfig
from tasks import cartpole_logic as logic

# a short run on Barto's task, as tests/rl/model_control's
SHORT = ModelControlConfig(track_limit=logic.BARTO_TRACK_LIMIT, force=logic.BARTO_FORCE,
                           num_actions=2, time_limit=400 * logic.CONTROL_TIMESTEP, max_trials=4,
                           warmup_transitions=5, refit_interval=20)


def test_run_seeds_returns_the_sweep_rows_of_common_run_seeds():
    from rl.experiments import model_control

    rows = model_control.run_seeds(SHORT, [8, 4])
    assert [row["seed"] for row in rows] == [8, 4]
    assert rows[0]["learning_failures_to_balance"] == rows[0]["failures"] == 1
    assert rows[0]["greedy_failures_to_balance"] is None
    assert [r["trial"] for r in rows[0]["records"]] == [1, 2]
    with pytest.raises(TypeError, match="ModelControlConfig"):
        model_control.run_seeds({"ridge": 1.0}, [0])


@pytest.mark.parametrize("field, value", [("tasks", "barto,moon"), ("controllers", ""),
                                          ("learner", '{"controller": "lqr"}'),
                                          ("learner", '{"nonsense": 1}'),
                                          ("integrator", "verlet")])
def test_bad_experiment_fields_raise_naming_the_field(field, value):
    from rl.experiments import model_control

    with pytest.raises(ValueError, match=field):
        model_control.ModelControlExperimentConfig(**{field: value})


def test_the_lookahead_horizon_is_cut_to_what_three_actions_allow():
    from rl.experiments import model_control

    config = model_control.ModelControlExperimentConfig(tasks="barto,chapter",
                                                        controllers="lookahead", horizon=8)
    assert [job[2].horizon for job in config.jobs()] == [8, 7]


def test_the_script_writes_its_run_directory(tmp_path):
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[3] / "scripts"))
    import model_control as script

    out = script.main(["--seeds", "2", "--first-seed", "7", "--max-trials", "2", "--tasks",
                       "barto", "--horizon", "2", "--workers", "1", "--learner",
                       '{"time_limit": 2.0}', "--out", str(tmp_path / "run")])
    names = {p.name for p in out.iterdir()}
    assert {"config.json", "trials.csv", "seeds.csv", "learners.json", "ecdf.png",
            "report.md"} <= names
    report = (out / "report.md").read_text()
    assert "| barto | lqr |" in report and "| barto | lookahead, n = 2 |" in report
    with pytest.raises(SystemExit):
        script.main(["--tasks", "moon", "--out", str(tmp_path / "bad")])
    assert not (tmp_path / "bad").exists()
