"""mutmut for this repository's layout: ``python bench/mutmut_layout.py run|show|results ...``.

The repository's ``policies/`` and ``train/`` install as ``ebvs_gym.policies`` and
``ebvs_gym.train`` (pyproject's ``package-dir``). mutmut names a mutant by its file's path
(``policies.geometry.x_...``) but records which tests reach it by the module's import name
(``ebvs_gym.policies.geometry.x_...``), and the mutated copies under ``mutants/`` are only
imported under the package's name if ``mutants/ebvs_gym`` holds them. So this runs mutmut's
own command line with two changes: links ``mutants/ebvs_gym/{policies,train}`` to the mutated
copies, and names those folders' mutants by their import name.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mutmut.__main__
import mutmut.mutation.file_mutation
import mutmut.utils.format_utils

# Folder at the repository's top -> the package it installs as.
INSTALLED_AS = {"policies": "ebvs_gym.policies", "train": "ebvs_gym.train"}

_path_name = mutmut.utils.format_utils.get_mutant_name


def get_mutant_name(relative_source_path: Path, mutant_method_name: str) -> str:
    """mutmut's name for a mutant, with the folder's installed package name in front."""
    name = _path_name(relative_source_path, mutant_method_name)
    folder, _, rest = name.partition(".")
    return f"{INSTALLED_AS[folder]}.{rest}" if folder in INSTALLED_AS else name


def link_installed_packages(mutants: Path = Path("mutants")) -> None:
    """``mutants/ebvs_gym/<folder>`` -> ``mutants/<folder>``, as the install maps them."""
    package = mutants / "ebvs_gym"
    package.mkdir(parents=True, exist_ok=True)
    for folder in INSTALLED_AS:
        link = package / folder
        if not link.is_symlink():
            link.symlink_to(Path("..") / folder, target_is_directory=True)


for module in (mutmut.__main__, mutmut.mutation.file_mutation, mutmut.utils.format_utils):
    module.get_mutant_name = get_mutant_name

if __name__ == "__main__":
    link_installed_packages()
    sys.exit(mutmut.__main__.cli())
