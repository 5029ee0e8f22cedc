"""The project installs as a wheel that carries its models."""

import pathlib
import subprocess
import sys
import zipfile

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_wheel_ships_packages_and_models(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "--wheel-dir", str(tmp_path), str(ROOT)],
                   check=True, capture_output=True, timeout=300, cwd=tmp_path)
    (wheel,) = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for module in ("rl/svi.py", "rl/planning.py", "tasks/__init__.py", "tasks/howard.py"):
        assert module in names
    models = sorted(p.name for p in (ROOT / "models").glob("*.xml"))
    assert models, "models/ holds no MJCF file"
    for model in models:
        assert f"tasks/models/{model}" in names
