"""The CMAC demonstrations script, on small settings."""

import csv
import json
import pathlib
import subprocess
import sys

import pytest

SCRIPTS = pathlib.Path(__file__).resolve().parents[1] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import cmac_demo  # noqa: E402

SMALL = ["--seeds", "2", "--storage-max", "256", "--samples-1d", "2000", "--samples-2d", "2000",
         "--offset-samples", "1000", "--offset-directions", "2",
         "--multiresolution-samples", "2000", "--drift-steps", "3000", "--drift-period", "10000",
         "--td-steps", "2000", "--td-runs", "2"]


def test_help():
    result = subprocess.run([sys.executable, str(SCRIPTS / "cmac_demo.py"), "--help"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and "--storage-max" in result.stdout


def test_small_run_writes_its_run_directory(tmp_path):
    assert cmac_demo.main(SMALL + ["--out", str(tmp_path)]) == tmp_path
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["seeds"] == 2 and config["storage_max"] == 256
    for figure in ("storage", "offsets", "multiresolution", "drift"):
        assert (tmp_path / f"{figure}.png").read_bytes()[:4] == b"\x89PNG"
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


@pytest.mark.parametrize("fields, error", [
    ({"seeds": 0}, ValueError), ({"noise": 2.0}, ValueError), ({"seeds": 2.5}, TypeError),
    ({"storage_min": 64, "storage_max": 32}, ValueError),
])
def test_config_is_validated(fields, error):
    with pytest.raises(error):
        cmac_demo.DemoConfig(**fields)


def test_storage_doubles_from_min_to_max():
    assert cmac_demo.DemoConfig().storage == (16, 32, 64, 128, 256, 512, 1024, 2048, 4096)
    assert cmac_demo.DemoConfig(storage_min=3, storage_max=20).storage == (3, 6, 12)
