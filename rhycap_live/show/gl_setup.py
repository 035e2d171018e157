"""Choosing how pyglet reaches OpenGL, before ``pyglet.window`` is imported: a real window
on the desktop's display, or headless EGL (offline renders, tests, no display).

No GL here; importing this module does not import ``pyglet.window``.
"""

from __future__ import annotations

import os
import sys


def display_available() -> bool:
    """Whether a desktop display is there to open a window on (X11 or Wayland)."""
    if sys.platform in ("win32", "darwin"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def use_headless(headless: bool) -> None:
    """Make pyglet render headless through EGL (True) or open real windows (False). Must
    come before the first ``import pyglet.window``; a later different choice is an error."""
    import pyglet

    if "pyglet.window" in sys.modules and bool(pyglet.options["headless"]) != headless:
        raise RuntimeError("pyglet.window was imported before the headless choice was made")
    pyglet.options["headless"] = headless
    pyglet.options["shadow_window"] = False


#: What to install where headless OpenGL does not start (Debian's package names).
INSTALL_HINT = "install Mesa's EGL (apt-get install libegl1 libgl1-mesa-dri)"


def gl_strings() -> tuple[str, str]:
    """``GL_VERSION`` and ``GL_RENDERER`` of a hidden 16x16 window, headless or on the
    display as ``use_headless`` chose; raises what pyglet raises where OpenGL does not start."""
    import pyglet.window

    window = pyglet.window.Window(16, 16, visible=False)
    try:
        info = window.context.get_info()
        return info.get_version_string(), info.get_renderer()
    finally:
        window.close()


def headless_gl_problem() -> str | None:
    """Why headless OpenGL does not start here (after ``use_headless(True)``), or None
    when a hidden EGL window opens."""
    try:
        gl_strings()
    except Exception as err:  # pyglet raises several kinds; all mean no GL here
        return str(err) or type(err).__name__
    return None
