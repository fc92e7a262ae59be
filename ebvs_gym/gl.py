"""Headless OpenGL for MuJoCo: which backend the imported ``mujoco`` module uses.

MuJoCo's Python bindings read ``MUJOCO_GL`` once, when ``mujoco`` is first imported, and
choose their ``GLContext`` class then. Importing :mod:`ebvs_gym` first sets
``MUJOCO_GL=egl``; when ``mujoco`` was imported earlier without it, the bindings use GLFW,
which needs a display. This module turns that silent mismatch into an error that says so.

It also guards against a second trap: a process that has made a GL context and then forks
(multiprocessing's default start method on Linux) leaves its child with Mesa's rendering
threads gone, and the child's first render hangs for ever. A renderer in such a child raises
instead, naming the fix (start workers with "forkserver" or "spawn").
"""

from __future__ import annotations

import os

import mujoco

__all__ = ["HEADLESS_BACKENDS", "check_gl_backend"]

HEADLESS_BACKENDS = ("egl", "osmesa")
_gl_pid: int | None = None  # the process that made this interpreter's first GL context


def check_gl_backend() -> str:
    """Return the GL backend mujoco uses, before a GL context is made in this process.

    Raises:
        RuntimeError: mujoco was imported with another backend (GLFW) than a headless one, or
            this process was forked from one that had already made a GL context.
    """
    global _gl_pid
    if _gl_pid is not None and _gl_pid != os.getpid():
        raise RuntimeError(
            "this process was forked from one that had already rendered with OpenGL; rendering "
            "here would hang. Start worker processes with the 'forkserver' or 'spawn' method, "
            "e.g. gymnasium.vector.AsyncVectorEnv(fns, context='forkserver') (SB3's "
            "SubprocVecEnv uses forkserver by default), or render only in the workers"
        )
    _gl_pid = os.getpid()
    backend = mujoco.GLContext.__module__.rsplit(".", 1)[-1]
    if backend not in HEADLESS_BACKENDS:
        raise RuntimeError(
            f"mujoco was imported with the {backend!r} GL backend "
            f"(MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} at its import), which needs a display; "
            "set MUJOCO_GL=egl before importing mujoco, or import ebvs_gym first"
        )
    return backend
