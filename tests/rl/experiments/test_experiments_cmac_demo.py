"""The CMAC demonstrations (`rl.experiments.cmac_demo`) and their script, on small settings."""

import csv
import json
import pathlib
import sys

import numpy as np
import pytest

SCRIPTS = pathlib.Path(__file__).resolve().parents[3] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import cmac_demo as script  # noqa: E402
from script_helpers import run_main  # noqa: E402
import tasks  # noqa: E402
from rl.tabular import planning  # noqa: E402
from rl.experiments import cmac_demo, summary  # noqa: E402

SMALL = ["--seeds", "2", "--storage-max", "256", "--samples-1d", "2000", "--samples-2d", "2000",
         "--offset-samples", "1000", "--offset-directions", "2",
         "--multiresolution-samples", "2000", "--drift-steps", "3000", "--drift-period", "10000",
         "--td-steps", "2000", "--td-runs", "2"]


def test_help():
    result = run_main(script.main, ["--help"])
    assert result.returncode == 0 and "--storage-max" in result.stdout


def test_small_run_writes_its_run_directory(tmp_path):
    assert script.main(SMALL + ["--out", str(tmp_path)]) == tmp_path
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["seeds"] == 2 and config["storage_max"] == 256
    for figure in ("storage", "offsets", "multiresolution", "drift"):
        assert (tmp_path / f"{figure}.png").read_bytes()[:4] == b"\x89PNG"
    assert b"\r" not in (tmp_path / "storage.csv").read_bytes()
    with open(tmp_path / "storage.csv") as f:
        rows = list(csv.DictReader(f))
    assert {int(row["storage"]) for row in rows} == {16, 32, 64, 128, 256}
    assert len(rows) == 2 * 5 * 2
    # With room for every region nothing collides; with 16 elements everything does.
    for row in rows:
        if int(row["storage"]) >= int(row["regions"]):
            assert float(row["colliding_fraction"]) == 0
        if row["storage"] == "16":
            assert float(row["colliding_fraction"]) == 1
    with open(tmp_path / "drift.csv") as f:
        assert {row["method"] for row in csv.DictReader(f)} == {"staged", "parallel"}
    report = (tmp_path / "report.md").read_text()
    for heading in ("## CMAC approximators", "### What hashing collisions cost",
                    "### Offsets", "### Vanilla against multiresolution", "### A drifting target",
                    "### TD(0) on the taxicab"):
        assert heading in report
    # Only the storage sweep has fewer elements than regions, so only it hashes.
    assert "fewer elements than regions: the storage sweep)" in report
    assert "sign test" in report


@pytest.mark.parametrize("fields, error", [
    ({"seeds": 0}, ValueError), ({"noise": 2.0}, ValueError), ({"seeds": 2.5}, TypeError),
    ({"storage_min": 64, "storage_max": 32}, ValueError), ({"parallel_ratio": 1.0}, ValueError),
    ({"staged_learning_rate": 0.0}, ValueError), ({"drift_steps": 11}, ValueError),
])
def test_config_is_validated(fields, error):
    with pytest.raises(error):
        cmac_demo.DemoConfig(**fields)


def test_storage_doubles_from_min_to_max():
    assert cmac_demo.DemoConfig().storage == (16, 32, 64, 128, 256, 512, 1024, 2048, 4096)
    assert cmac_demo.DemoConfig(storage_min=3, storage_max=20).storage == (3, 6, 12)


TINY = cmac_demo.DemoConfig(
    seeds=2, storage_min=256, storage_max=512, samples_1d=200, samples_2d=200,
    offset_samples=100, offset_directions=1, multiresolution_samples=200, drift_steps=120,
    drift_period=1000, td_steps=500, td_runs=2)


@pytest.fixture(scope="module")
def tiny():
    steps = []
    return cmac_demo.run(TINY, progress=steps.append), sum(steps)


def test_run_gives_every_demonstration(tiny):
    results, steps = tiny
    assert steps == TINY.total_steps
    storage = results["storage"]
    assert sorted(storage) == [(1, 256), (1, 512), (2, 256), (2, 512)]
    assert storage[1, 512]["regions"] == 264 and np.all(storage[1, 512]["colliding"] == 0)
    assert np.all(storage[1, 256]["colliding"] > 0)
    assert all(entry["rmse"].shape == (2,) for entry in storage.values())
    assert sorted(results["fits"]) == [256, 512] and results["fits"][256].shape == (101,)
    offsets = results["offsets"]
    assert offsets["at"] == [10, 33, 100]
    assert set(offsets["curves"]) == {(d, 0, o) for d in (2, 3) for o in cmac_demo.OFFSETS}
    assert set(results["multiresolution"]["curves"]) == {
        "vanilla (16², β = 0.1)", "multiresolution, staged", "multiresolution, parallel"}
    assert max(results["drift"]["curves"]["parallel"]) == 120
    assert results["drift"]["end_of_stages"] == 120 // 12 * 4


def test_td_values_approach_the_exact_ones(tiny):
    td = tiny[0]["td"]
    env = tasks.load("howard", "taxicab")
    exact = planning.policy_iteration(env.transitions, env.rewards, 0.4, env.available)
    np.testing.assert_array_equal(td["plan"].policy, exact.policy)
    for values in td["values"].values():
        np.testing.assert_allclose(values.mean(axis=0), exact.values, rtol=0.1)


def test_write_writes_the_run_directory(tiny, tmp_path):
    assert cmac_demo.write(tiny[0], tmp_path) == tmp_path
    names = {"storage", "offsets", "multiresolution", "drift"}
    assert {p.name for p in tmp_path.iterdir()} == (
        {f"{n}.csv" for n in names} | {f"{n}.png" for n in names}
        | {"td.csv", "summary.json", "report.md"})
    rows = summary.read(tmp_path)
    assert [("parallel" in r["ours"], r["seeds"]) for r in rows] == [(True, 2), (True, 2)]
    assert "drifting" in rows[1]["claim"] and rows[1]["verdict"] in ("holds", "does not hold")
    with open(tmp_path / "storage.csv") as f:
        assert len(list(csv.DictReader(f))) == 4 * 2
    report = (tmp_path / "report.md").read_text()
    assert report.startswith("## CMAC approximators") and "| 512 |" in report


@pytest.mark.parametrize("field, value", [("offset_directions", 0), ("td_runs", 2000),
                                          ("drift_steps", 5)])
def test_a_bad_field_is_named(field, value):
    with pytest.raises(ValueError, match=field):
        cmac_demo.DemoConfig(**{field: value})
