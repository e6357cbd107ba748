"""Choosing MuJoCo's OpenGL library for offscreen rendering on a machine with no screen.

MuJoCo picks its GL library from the ``MUJOCO_GL`` environment variable once, when
``mujoco`` is first imported. slipmj renders headless by default:

1. ``MUJOCO_GL`` set by the user is respected as it is;
2. otherwise EGL (with Mesa's software rasteriser where there is no GPU: Debian's
   ``libegl1`` and ``libgl1-mesa-dri``);
3. otherwise OSMesa (Debian's ``libosmesa6``).

Which one works is probed in a child process, because a backend that fails to load
can leave the importing process unable to try another.
"""

from __future__ import annotations

import os
import subprocess
import sys

from slipmj.errors import UnavailableError

#: Headless GL libraries MuJoCo can use (values of MUJOCO_GL), in the order tried.
GL_LIBRARIES = ("egl", "osmesa")

_PROBE = """
import mujoco
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size="1"/></worldbody></mujoco>')
r = mujoco.Renderer(m, 8, 8)
r.update_scene(mujoco.MjData(m))
r.render()
"""


class GLUnavailable(UnavailableError):
    """No OpenGL library can render offscreen here."""


def gl_library_works(name: str, timeout: float = 60.0) -> bool:
    """True if MuJoCo can create an offscreen context with backend ``name``."""
    env = dict(os.environ, MUJOCO_GL=name)
    if name == "osmesa":
        env["PYOPENGL_PLATFORM"] = "osmesa"
    try:
        probe = subprocess.run([sys.executable, "-c", _PROBE], env=env, timeout=timeout,
                               capture_output=True)
    except (subprocess.TimeoutExpired, OSError):
        return False
    return probe.returncode == 0


def select_gl_library() -> str:
    """Sets ``MUJOCO_GL`` to a working headless backend and returns its name.

    Must run before ``mujoco`` is imported in this process, unless ``MUJOCO_GL`` was
    already set (then it is returned unchecked).

    Raises:
      GLUnavailable: with the packages to install, if neither EGL nor OSMesa works,
        or if mujoco was imported before a backend could be chosen.
    """
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen:
        return chosen
    if "mujoco" in sys.modules:
        raise GLUnavailable(
            "mujoco was imported before a GL library was chosen; set MUJOCO_GL=egl "
            "(or osmesa) in the environment before importing mujoco"
        )
    for name in GL_LIBRARIES:
        if gl_library_works(name):
            os.environ["MUJOCO_GL"] = name
            if name == "osmesa":
                os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
            return name
    raise GLUnavailable(
        "no headless OpenGL found: install Debian's libegl1 and libgl1-mesa-dri (EGL) "
        "or libosmesa6 (OSMesa), e.g. with `bash .ci/install`"
    )
