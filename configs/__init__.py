"""YAML overlays shipped in the package, found by name from anywhere (a clone or a wheel).

Three kinds, one folder each: env presets (``env/``: ``--config NAME``, ``gym.make(...,
config="noisy")``), the scripted controller's gains and speeds (``policy/``: ``--policy
ebvs:NAME``) and training runs (``train/``: ``ebvs-train NAME``). `config_path` turns what a
user typed into the file to read: a YAML path that exists wins over a name::

    from ebvs_gym.configs import config_path, shipped_names

    shipped_names("policy")             # ['exact_pixels', 'fast']
    config_path("policy", "fast")       # .../ebvs_gym/configs/policy/fast.yaml
    config_path("train", "mine.yaml")   # mine.yaml, where it exists
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from ebvs_gym.config import ConfigError

__all__ = ["KINDS", "config_path", "shipped_names"]

KINDS = {"env": "env preset", "policy": "policy config", "train": "training config"}
SUFFIXES = (".yaml", ".yml")


def _folder(kind: str) -> Path:
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r} is not one of {', '.join(KINDS)}")
    # pip installs a package as files, so the resource is a path (no zip import to extract).
    return Path(str(resources.files(__name__) / kind))


def shipped_names(kind: str) -> list[str]:
    """The names of the YAML files shipped in the package's ``configs/KIND/``, sorted.

    Raises:
        ValueError: ``kind`` is not "env", "policy" or "train".
    """
    return sorted(p.stem for p in _folder(kind).iterdir() if p.suffix == ".yaml")


def config_path(kind: str, spec: str | os.PathLike) -> Path:
    """The YAML file ``spec`` names: a file that exists, else the shipped one of that name.

    ``spec`` may be a path (``configs/policy/fast.yaml``, ``~/my.yaml``), which wins where it
    exists; a shipped name (``fast``, or ``fast.yaml``); or the clone's path of a shipped file
    (``configs/policy/fast.yaml``) run outside the clone, which is that shipped file.

    Raises:
        ConfigError: ``spec`` is neither a file nor a shipped name (the message lists them).
        ValueError: ``kind`` is not "env", "policy" or "train".
    """
    path = Path(spec).expanduser()
    if path.is_file():
        return path
    names = shipped_names(kind)
    stem = path.stem if path.suffix in SUFFIXES else path.name
    in_clone = path.parent.parts[-2:] == ("configs", kind)  # e.g. configs/policy/fast.yaml
    if stem in names and (path.parent == Path(".") or in_clone):
        return _folder(kind) / f"{stem}.yaml"
    shipped = f"shipped {KINDS[kind]}s: {', '.join(names)}"
    if path.suffix in SUFFIXES or path.parent != Path("."):  # meant as a path
        raise ConfigError(f"config file {spec} does not exist ({shipped})")
    raise ConfigError(f"{spec} is neither a YAML file nor a shipped {KINDS[kind]}; {shipped}")
