"""The package picks an off-screen GL backend itself, and says what to install when none
loads: real subprocesses, with the backends' libraries made unloadable."""

import os
import subprocess
import sys

import pytest

from tasks import gl

RENDER = """
import os, tasks
print("MUJOCO_GL", os.environ.get("MUJOCO_GL"), os.environ.get("MUJOCO_EGL_DEVICE_ID"))
frame = tasks.load("cartpole", "balance").physics.render(48, 64, camera_id="tracking")
print("frame", frame.shape, int(frame.std() > 10))
"""


def run(code, tmp_path, hide=(), **environ):
    """Runs `code` in a fresh Python with MUJOCO_GL unset unless given, and the C libraries
    `hide` (e.g. "EGL") unloadable: a file that is not a library stands first on the
    library path under each name PyOpenGL and `tasks.gl` try."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    if hide:
        stubs = tmp_path / "hidden"
        stubs.mkdir(exist_ok=True)
        for name in hide:
            for suffix in ["", *(f".{i}" for i in range(10))]:
                (stubs / f"lib{name}.so{suffix}").write_text("not a library")
        env["LD_LIBRARY_PATH"] = f"{stubs}:{env.get('LD_LIBRARY_PATH', '')}"
    env.update(environ)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=300)


def test_unset_mujoco_gl_renders_through_egl(tmp_path):
    result = run(RENDER, tmp_path)
    assert result.returncode == 0, result.stderr
    # one EGL device here, Mesa's software one: dm_control's own choice stands
    assert "MUJOCO_GL egl None" in result.stdout and "frame (48, 64, 3) 1" in result.stdout


def test_egl_prefers_a_gpu_to_a_software_device_listed_first():
    environ = {}
    gl.prefer_gpu([(0, True), (2, False)], environ)       # (index, software)
    assert environ == {"MUJOCO_EGL_DEVICE_ID": "2"}
    for devices, environ in (([(0, False), (1, True)], {}), ([(0, True)], {}),
                             ([(0, True), (1, False)], {"MUJOCO_EGL_DEVICE_ID": "0"})):
        before = dict(environ)
        gl.prefer_gpu(devices, environ)
        assert environ == before


def test_without_any_backend_the_first_render_names_the_packages(tmp_path):
    result = run(RENDER, tmp_path, hide=("EGL", "OSMesa"))
    assert result.returncode == 1
    assert "MUJOCO_GL None" in result.stdout     # importing works; only rendering needs GL
    message = result.stderr.strip().splitlines()[-1]
    assert message.startswith("RuntimeError: no off-screen OpenGL backend works: egl: ")
    for package in ("libegl1", "libegl-mesa0", "libosmesa6"):
        assert package in message


def test_an_explicit_egl_that_does_not_load_stops_the_import(tmp_path):
    result = run("import tasks", tmp_path, hide=("EGL",), MUJOCO_GL="egl")
    assert result.returncode == 1
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("ImportError: MUJOCO_GL=egl cannot render: egl: ")
    assert "libegl1 and libegl-mesa0" in last


def test_an_explicit_osmesa_that_does_not_load_names_its_package(tmp_path):
    result = run(RENDER, tmp_path, hide=("OSMesa",), MUJOCO_GL="osmesa")
    assert result.returncode == 1 and "MUJOCO_GL osmesa None" in result.stdout
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("RuntimeError: MUJOCO_GL=osmesa cannot render: osmesa: ")
    assert "install libosmesa6" in last


@pytest.mark.skipif(gl.problem("osmesa") is not None,
                    reason="OSMesa (libosmesa6) is not installed here")
def test_without_egl_osmesa_is_chosen(tmp_path):
    result = run(RENDER, tmp_path, hide=("EGL",))
    assert result.returncode == 0, result.stderr
    assert "MUJOCO_GL osmesa None" in result.stdout and "frame (48, 64, 3) 1" in result.stdout


def test_shadows_are_drawn_only_on_a_gpu():
    import numpy as np

    import tasks

    physics = tasks.load("cartpole", "balance").physics
    physics.data.qpos[1] = 0.1
    physics.forward()

    def frame(**kwargs):
        return physics.render(120, 160, camera_id="tracking", **kwargs)

    on, off = (frame(render_flag_overrides={"shadow": s}) for s in (True, False))
    assert np.abs(on.astype(int) - off).sum(axis=2).astype(bool).sum() > 50   # a shadow
    # no GPU here: Mesa's llvmpipe draws, and the default is the frame without shadows
    np.testing.assert_array_equal(frame(), off if gl.software(physics) else on)
