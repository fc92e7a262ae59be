"""What the evaluation programs share on their command lines (ebvs-eval, ebvs-compare,
ebvs-record, ebvs-calibrate): the one-line parser and its argument types, the error they
print as one line, and the checks of the outputs they write."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from ebvs_gym.configs import shipped_names

from ebvs_gym.cli import OneLineParser, unwritable
from ebvs_gym.envs.config import preset_names

__all__ = [
    "EvaluationError",
    "OneLineParser",
    "add_parallel_options",
    "check_output",
    "clear_output",
    "env_config_help",
    "non_negative_int",
    "policy_help",
    "positive_int",
    "train_config_help",
]


class EvaluationError(ValueError):
    """A bad argument of `evaluate`: ``ebvs-eval`` and ``ebvs-compare`` print it as one line
    and exit 2."""


def check_output(option: str, path: Path, overwrite: bool, marker: str | None = None) -> None:
    """Refuse to replace a past run's output silently.

    Args:
        option: the command line's name for ``path``, e.g. ``--out``.
        path: a file, or a folder where ``marker`` is given.
        overwrite: allow replacing ``path``.
        marker: the file every run writes into its folder; with ``overwrite``, a non-empty
            folder holding none is no past run's and is refused too (clearing it could lose
            other work).

    Raises:
        EvaluationError: ``path`` cannot be written (`ebvs_gym.cli.unwritable`), exists (as a
            non-empty folder) without ``overwrite``, is a folder where a file goes or the
            other way round, or is no past run's folder.
    """
    problem = unwritable(path)
    if problem is not None:
        raise EvaluationError(f"{option} {path}: {problem}")
    folder = marker is not None
    if not path.exists() or (folder and path.is_dir() and not any(path.iterdir())):
        return
    if folder and not path.is_dir():
        raise EvaluationError(f"{option} {path} is a file: name a folder")
    if not folder and path.is_dir():
        raise EvaluationError(f"{option} {path} is a folder: name a file")
    if not overwrite:
        what = "is not empty (a folder holds one run)" if folder else "exists"
        raise EvaluationError(
            f"{option} {path} {what}: pass --overwrite to replace it, or choose another {option}"
        )
    if folder and not (path / marker).is_file():
        raise EvaluationError(
            f"{option} {path} holds no {marker}, so no past run: --overwrite does not clear "
            f"it; choose an empty or new {option}"
        )


def clear_output(path: Path, folder: bool) -> None:
    """Empty ``path`` (made where missing) if ``folder``, else remove it where it exists."""
    if not folder:
        path.unlink(missing_ok=True)
        return
    path.mkdir(parents=True, exist_ok=True)
    for entry in path.iterdir():
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()


def env_config_help(what: str = "env config") -> str:
    """``--config``'s help: ``what``, then the presets it may name (the registry's, so never
    stale) or a YAML path."""
    return (
        f"{what}: a preset ({', '.join(preset_names())}) or a YAML path; "
        "several joined by + are laid in turn (textured+clutter)"
    )


def policy_help(forms: str) -> str:
    """``--policy``'s help: the spec's ``forms``, then the shipped controller configs that
    ``ebvs:NAME`` may name."""
    return f"{forms}; ebvs:NAME names a shipped config ({', '.join(shipped_names('policy'))})"


def train_config_help() -> str:
    """The training config argument's help: a path, or the shipped configs' names."""
    return f"a training YAML, or the name of a shipped one ({', '.join(shipped_names('train'))})"


def positive_int(text: str) -> int:
    """An argparse type: an integer of at least 1."""
    if not text.strip().isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 (an integer), got {text!r}")
    return int(text)


def non_negative_int(text: str) -> int:
    """An argparse type: an integer of at least 0."""
    if not text.strip().isdigit():
        raise argparse.ArgumentTypeError(f"must be at least 0 (an integer), got {text!r}")
    return int(text)


def add_parallel_options(parser: argparse.ArgumentParser) -> None:
    """``--workers N`` and ``--ray [ADDRESS]``, shared by ebvs-eval and ebvs-compare."""
    add = parser.add_argument
    add("--workers", type=positive_int, default=1, help="episodes at once, local processes")
    add(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="episodes as Ray tasks: on a cluster's ADDRESS, or a local Ray runtime",
    )
