"""What every program's command line shares: a mistake is one line on stderr and exit status
2, the help reads as plain text (the docstrings it comes from are reStructuredText), and an
output that cannot be written is refused before any work.

    parser = OneLineParser(prog="ebvs-x", description=__doc__.split("\\n\\n")[0])
    problem = unwritable(args.out)  # None, or why not: "notes.txt is a file, not a folder"
"""

from __future__ import annotations

import argparse
import re
import tempfile
from pathlib import Path
from typing import Any, NoReturn

__all__ = ["OneLineParser", "kernels_cached", "plain_text", "unwritable"]

# Modules whose numba kernels (cache=True) every env in obs mode "features" compiles: the
# event camera, the default detector, the heat-map and the arm's inner loop.
ENV_KERNEL_MODULES = ("camera/dvs.py", "perception/eharris.py", "perception/heatmap.py",
                      "sim/robot.py")  # fmt: skip

_ROLE = re.compile(r":[\w.:-]+:`([^`]*)`")  # :func:`name`, :data:`EVENT_DTYPE`
_LITERAL = re.compile(r"``([^`]*)``")  # ``ebvs-eval``
_REFERENCE = re.compile(r"`([^`]*)`")  # `evaluate`


def plain_text(text: str) -> str:
    """``text`` without reStructuredText's inline markup: ``x``, `x` and :role:`x` read x."""
    return _REFERENCE.sub(r"\1", _LITERAL.sub(r"\1", _ROLE.sub(r"\1", text)))


class OneLineParser(argparse.ArgumentParser):
    """argparse with errors on one line of stderr (no usage block), exit status 2, help in
    plain text, and by default every option's default in ``--help``."""

    def __init__(self, **kwargs: Any):
        kwargs.setdefault("formatter_class", argparse.ArgumentDefaultsHelpFormatter)
        super().__init__(**kwargs)

    def format_help(self) -> str:
        return plain_text(super().format_help())

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def unwritable(path: str | Path) -> str | None:
    """Why nothing can be written at ``path`` (a file there, or a folder made there and files
    in it), or None where it can: the folders it would go in end at a file, or the nearest
    existing one takes no new file (read-only, ``/proc``, no permission).

    Only a temporary file is made (and removed) to find out; nothing else is touched.
    """
    path = Path(path).expanduser()
    folder = path if path.is_dir() else path.parent
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is a file, not a folder"
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        return f"nothing can be written in {existing} ({exc.strerror or exc})"
    return None


def kernels_cached() -> bool:
    """Whether numba's cache holds the kernels an env compiles (`ENV_KERNEL_MODULES`), of
    their present source: where not (the first run, or the first after an edit), the first
    episode spends about a minute compiling them."""
    import numba

    package = Path(__file__).parent
    for module in ENV_KERNEL_MODULES:
        source = package / module
        if numba.config.CACHE_DIR:  # numba's own tree of folders under it
            indexes = Path(numba.config.CACHE_DIR).rglob(f"{source.stem}.*.nbi")
        else:
            indexes = (source.parent / "__pycache__").glob(f"{source.stem}.*.nbi")
        stamp = source.stat().st_mtime
        if not any(index.stat().st_mtime >= stamp for index in indexes):
            return False
    return True
