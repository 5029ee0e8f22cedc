"""Every Python example in the README runs as written."""

import os
import pathlib
import re
import subprocess
import sys

import pytest

README = (pathlib.Path(__file__).resolve().parents[1] / "README.md").read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", README, re.S)


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs(index, tmp_path):
    # The TOML example is the file the load_file example reads.
    (tmp_path / "mdp.toml").write_text(re.findall(r"```toml\n(.*?)```", README, re.S)[0])
    result = subprocess.run([sys.executable, "-c", BLOCKS[index]], cwd=tmp_path,
                            capture_output=True, text=True, timeout=300,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    assert result.returncode == 0, result.stderr
