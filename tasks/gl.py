"""The off-screen OpenGL backend, chosen before MuJoCo and dm_control load one.

`tasks` imports this module first. When `MUJOCO_GL` is unset it sets it to the
first of EGL and OSMesa whose system library loads and works (EGL: a device
initialises a display; OSMesa: the library has `OSMesaCreateContextExt`), so
rendering works on a headless machine with no set-up. EGL takes dm_control's
first device that initialises, an NVIDIA GPU where its driver provides EGL,
Mesa's software renderer otherwise. A `MUJOCO_GL` already set is kept; an
explicit `egl` that does not work stops the import (dm_control would fail there
too), with the message below. When no backend works the first render stops
(`require`) with one line naming the system package each backend needs.
Import `tasks` before `dm_control` for the choice to take effect.
"""

import ctypes
import os

PACKAGES = {"egl": "libegl1 and libegl-mesa0 (or the NVIDIA driver's EGL)",
            "osmesa": "libosmesa6"}
_EGL_PLATFORM_DEVICE = 0x313F
_SOFTWARE = ("llvmpipe", "softpipe", "swrast", "software rasterizer")


def _library(name):
    """The C library `lib<name>.so`, tried under PyOpenGL's names (unversioned, then
    .so.9 down to .so.0), so that the library probed is the one it would load."""
    error = None
    for suffix in ["", *(f".{i}" for i in range(9, -1, -1))]:
        try:
            return ctypes.CDLL(f"lib{name}.so{suffix}")
        except OSError as failure:
            error = error or failure
    raise OSError(f"lib{name}.so* does not load ({error})")


def _probe_egl():
    """Raises OSError unless EGL loads and one of its devices initialises a display."""
    egl = _library("EGL")
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    query = egl.eglGetProcAddress(b"eglQueryDevicesEXT")
    get_display = egl.eglGetProcAddress(b"eglGetPlatformDisplayEXT")
    if not (query and get_display):
        raise OSError("EGL offers no device enumeration (no EGL vendor library)")
    query = ctypes.CFUNCTYPE(ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p),
                             ctypes.POINTER(ctypes.c_int))(query)
    get_display = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p,
                                   ctypes.c_void_p)(get_display)
    count = ctypes.c_int(0)
    query(0, None, ctypes.byref(count))
    devices = (ctypes.c_void_p * max(count.value, 1))()
    query(count.value, devices, ctypes.byref(count))
    egl.eglInitialize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    egl.eglTerminate.argtypes = [ctypes.c_void_p]
    for device in devices[:count.value]:
        display = get_display(_EGL_PLATFORM_DEVICE, device, None)
        if display and egl.eglInitialize(display, None, None):
            egl.eglTerminate(display)
            return
    raise OSError(f"none of EGL's {count.value} devices initialises a display")


def _probe_osmesa():
    """Raises OSError unless OSMesa loads with the entry point dm_control calls."""
    if not hasattr(_library("OSMesa"), "OSMesaCreateContextExt"):
        raise OSError("libOSMesa has no OSMesaCreateContextExt")


PROBES = {"egl": _probe_egl, "osmesa": _probe_osmesa}


def problem(backend):
    """Why `backend` ("egl" or "osmesa") cannot render here, or None if it can."""
    try:
        PROBES[backend]()
    except (OSError, AttributeError) as error:
        return f"{backend}: {error}; install {PACKAGES[backend]}"
    return None


def choose(environ=os.environ):
    """Sets `environ["MUJOCO_GL"]` to the first working backend when it is unset (and
    PYOPENGL_PLATFORM, if set, names one of them); returns the problem that will stop
    the first render, or None."""
    requested = environ.get("MUJOCO_GL")
    if requested is not None:
        found = problem(requested) if requested in PROBES else None
        if found is None:
            return None
        message = f"MUJOCO_GL={requested} cannot render: {found}, or unset MUJOCO_GL"
        if requested == "egl":
            raise ImportError(message)
        return message
    platform = environ.get("PYOPENGL_PLATFORM")
    candidates = [platform] if platform in PROBES else [] if platform else list(PROBES)
    problems = []
    for backend in candidates:
        found = problem(backend)
        if found is None:
            environ["MUJOCO_GL"] = backend
            return None
        problems.append(found)
    if not problems:
        return None
    return ("no off-screen OpenGL backend works: " + "; ".join(problems)
            + " (Debian/Ubuntu package names), or set MUJOCO_GL=glfw to render on a display")


PROBLEM = choose()


def require():
    """Raises RuntimeError (one line, naming the packages) when no backend can render."""
    if PROBLEM is not None:
        raise RuntimeError(PROBLEM)


def software(physics):
    """Whether `physics` renders through a software rasteriser (Mesa's llvmpipe,
    softpipe or swrast, as on a machine without a GPU), from the GL_RENDERER string
    of its context; the answer is the same for every context of the process."""
    global _software
    if _software is None:
        from OpenGL import GL
        with physics.contexts.gl.make_current() as context:
            name = context.call(GL.glGetString, GL.GL_RENDERER) or b""
        _software = any(word in name.decode(errors="replace").lower() for word in _SOFTWARE)
    return _software


_software = None
