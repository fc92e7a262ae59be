"""Headless OpenGL for MuJoCo: which backend the imported ``mujoco`` module uses.

MuJoCo's Python bindings read ``MUJOCO_GL`` once, when ``mujoco`` is first imported, and
choose their ``GLContext`` class then. Importing :mod:`ebvs_gym` first sets
``MUJOCO_GL=egl``; when ``mujoco`` was imported earlier without it, the bindings use GLFW,
which needs a display. This module turns that silent mismatch into an error that says so.
"""

from __future__ import annotations

import os

import mujoco

__all__ = ["HEADLESS_BACKENDS", "check_gl_backend"]

HEADLESS_BACKENDS = ("egl", "osmesa")


def check_gl_backend() -> str:
    """Return the GL backend mujoco uses; raise if it is not a headless one.

    Raises:
        RuntimeError: mujoco was imported with another backend (GLFW) than a headless one.
    """
    backend = mujoco.GLContext.__module__.rsplit(".", 1)[-1]
    if backend not in HEADLESS_BACKENDS:
        raise RuntimeError(
            f"mujoco was imported with the {backend!r} GL backend "
            f"(MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} at its import), which needs a display; "
            "set MUJOCO_GL=egl before importing mujoco, or import ebvs_gym first"
        )
    return backend
