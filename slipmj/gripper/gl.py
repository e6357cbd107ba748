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


#: Values of MUJOCO_GL that ``import mujoco`` accepts on Linux (mujoco.rendering.classic.
#: gl_context); any other value makes the import itself fail, even for a command that
#: never renders.
MUJOCO_GL_VALUES = (
    "egl",
    "osmesa",
    "glfw",
    "glx",
    "enable",
    "enabled",
    "on",
    "true",
    "1",
    "disable",
    "disabled",
    "off",
    "false",
    "0",
    "",
)
#: What the user had set MUJOCO_GL to, where it was not a value MuJoCo knows (None: fine).
_rejected: str | None = None


def tolerate_bad_mujoco_gl() -> None:
    """Lets ``import mujoco`` succeed whatever MUJOCO_GL says: an unknown value (which
    makes the import raise) is replaced by ``disable`` (no rendering) and remembered, so
    that only a command that renders fails, with one line naming the value
    (:func:`select_gl_library`). Called when slipmj.gripper is imported, before mujoco."""
    global _rejected
    value = os.environ.get("MUJOCO_GL")
    if value is None or value.strip().lower() in MUJOCO_GL_VALUES:
        return
    if "mujoco" not in sys.modules:
        _rejected = value
        os.environ["MUJOCO_GL"] = "disable"


def check_gl_value() -> None:
    """Raises GLUnavailable, naming the value, if MUJOCO_GL was one MuJoCo does not know."""
    if _rejected is not None:
        raise GLUnavailable(
            f"MUJOCO_GL={_rejected!r} is not a GL library MuJoCo knows "
            f"(expected one of {', '.join(GL_LIBRARIES)} for headless "
            "rendering, or glfw with a display; unset it to let slipmj "
            "choose)"
        )


def gl_library_works(name: str, timeout: float = 60.0) -> bool:
    """True if MuJoCo can create an offscreen context with backend ``name``."""
    env = dict(os.environ, MUJOCO_GL=name)
    if name == "osmesa":
        env["PYOPENGL_PLATFORM"] = "osmesa"
    try:
        probe = subprocess.run(
            [sys.executable, "-c", _PROBE], env=env, timeout=timeout, capture_output=True
        )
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
    check_gl_value()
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
