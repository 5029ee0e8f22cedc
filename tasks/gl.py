"""The off-screen OpenGL backend, chosen before MuJoCo and dm_control load one.

`tasks` imports this module first. When `MUJOCO_GL` is unset it sets it to the
first of EGL and OSMesa whose system library loads and works (EGL: a device
initialises a display; OSMesa: the library has `OSMesaCreateContextExt`), so
rendering works on a headless machine with no set-up. On EGL dm_control takes the
first device that initialises; where that is Mesa's software device and a GPU's
(NVIDIA's, where its driver provides EGL) also works, `MUJOCO_EGL_DEVICE_ID` is set
to the GPU's, unless set already. A `MUJOCO_GL` already set is kept; an
explicit `egl` that does not work stops the import (dm_control would fail there
too), with the message below. When no backend works the first render stops
(`require`) with one line naming the system package each backend needs.
Import `tasks` before `dm_control` for the choice to take effect.
"""

import ctypes
import os

PACKAGES = {"egl": "libegl1 and libegl-mesa0 (or the NVIDIA driver's EGL)",
            "osmesa": "libosmesa6"}
_EGL_PLATFORM_DEVICE, _EGL_EXTENSIONS = 0x313F, 0x3055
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
    """(index, software) of each EGL device that initialises a display, in EGL's order
    (software: Mesa's software device); OSError when EGL does not load or none does."""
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
    describe = egl.eglGetProcAddress(b"eglQueryDeviceStringEXT")
    describe = describe and ctypes.CFUNCTYPE(ctypes.c_char_p, ctypes.c_void_p,
                                             ctypes.c_int)(describe)
    egl.eglInitialize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    egl.eglTerminate.argtypes = [ctypes.c_void_p]
    working = []
    for index, device in enumerate(devices[:count.value]):
        display = get_display(_EGL_PLATFORM_DEVICE, device, None)
        if display and egl.eglInitialize(display, None, None):
            egl.eglTerminate(display)
            extensions = (describe and describe(device, _EGL_EXTENSIONS)) or b""
            working.append((index, b"EGL_MESA_device_software" in extensions))
    if not working:
        raise OSError(f"none of EGL's {count.value} devices initialises a display")
    return working


def _probe_osmesa():
    """[]; OSError unless OSMesa loads with the entry point dm_control calls."""
    if not hasattr(_library("OSMesa"), "OSMesaCreateContextExt"):
        raise OSError("libOSMesa has no OSMesaCreateContextExt")
    return []


PROBES = {"egl": _probe_egl, "osmesa": _probe_osmesa}


def _probe(backend):
    """(EGL's working devices, None), or (None, why `backend` cannot render)."""
    try:
        return PROBES[backend](), None
    except (OSError, AttributeError) as error:
        return None, f"{backend}: {error}; install {PACKAGES[backend]}"


def problem(backend):
    """Why `backend` ("egl" or "osmesa") cannot render here, or None if it can."""
    return _probe(backend)[1]


def prefer_gpu(devices, environ):
    """Points dm_control (which takes EGL's first working device) at the first GPU among
    `devices` when a software device comes first and MUJOCO_EGL_DEVICE_ID is unset."""
    gpus = [index for index, software in devices if not software]
    if gpus and devices[0][1] and "MUJOCO_EGL_DEVICE_ID" not in environ:
        environ["MUJOCO_EGL_DEVICE_ID"] = str(gpus[0])


def choose(environ=os.environ):
    """Sets `environ["MUJOCO_GL"]` to the first working backend when it is unset (and
    PYOPENGL_PLATFORM, if set, names one of them); returns the problem that will stop
    the first render, or None."""
    requested = environ.get("MUJOCO_GL")
    if requested is not None:
        if requested not in PROBES:
            return None
        devices, found = _probe(requested)
        if found is None:
            prefer_gpu(devices, environ)
            return None
        message = f"MUJOCO_GL={requested} cannot render: {found}, or unset MUJOCO_GL"
        if requested == "egl":
            raise ImportError(message)
        return message
    platform = environ.get("PYOPENGL_PLATFORM")
    candidates = [platform] if platform in PROBES else [] if platform else list(PROBES)
    problems = []
    for backend in candidates:
        devices, found = _probe(backend)
        if found is None:
            environ["MUJOCO_GL"] = backend
            prefer_gpu(devices, environ)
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
