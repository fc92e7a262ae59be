"""mutmut for this repository's layout: ``python bench/mutmut_layout.py run|show|results ...``.

The repository's ``policies/`` and ``train/`` install as ``ebvs_gym.policies`` and
``ebvs_gym.train`` (pyproject's ``package-dir``). mutmut names a mutant by its file's path
(``policies.geometry.x_...``) but records which tests reach it by the module's import name
(``ebvs_gym.policies.geometry.x_...``), and the mutated copies under ``mutants/`` are only
imported under the package's name if ``mutants/ebvs_gym`` holds them. So this runs mutmut's
own command line with two changes: links ``mutants/ebvs_gym/{policies,train}`` to the mutated
copies, and names those folders' mutants by their import name.

``--njit`` (first argument, before mutmut's own): also mutate the numba kernels. mutmut
leaves every decorated function alone, so by default the ``@njit`` kernels (the DVS's
per-pixel loops) are never mutated. With ``--njit`` a function whose one decorator is
``njit``/``njit(...)`` without ``inline=`` is mutated like an undecorated one: its mutated
copies and its original stay compiled (each mutant compiles on its first call, JIT on), and
only its trampoline, which Python calls, is left uncompiled. Inline kernels (``inline=...``)
are only called from compiled code, which cannot call a Python trampoline, so they stay
unmutated. The option changes which mutants exist: remove ``mutants/`` when switching it on
or off, and run it on the kernels' mutants alone, e.g.
``python bench/mutmut_layout.py --njit run "ebvs_gym.camera.dvs.x__*" --max-children 1``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import libcst as cst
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


def _is_njit(decorator: cst.Decorator) -> bool:
    """``@njit`` or ``@njit(...)`` without ``inline=``."""
    node = decorator.decorator
    if isinstance(node, cst.Call):
        if any(arg.keyword is not None and arg.keyword.value == "inline" for arg in node.args):
            return False
        node = node.func
    return isinstance(node, cst.Name) and node.value == "njit"


def _kernel(node: cst.CSTNode) -> bool:
    """A function compiled by ``@njit`` alone and called from Python."""
    return (
        isinstance(node, cst.FunctionDef)
        and len(node.decorators) == 1
        and _is_njit(node.decorators[0])
    )


def mutate_njit_kernels() -> None:
    """Let mutmut mutate the ``@njit`` kernels, their trampolines left uncompiled."""
    file_mutation = mutmut.mutation.file_mutation
    visitor = file_mutation.MutationVisitor
    skip = visitor._skip_node_and_children
    arrange = file_mutation.function_trampoline_arrangement

    def skip_node_and_children(self, node):
        # mutmut skips a decorated function: judge a kernel as if it had no decorator.
        return skip(self, node.with_changes(decorators=[]) if _kernel(node) else node)

    def function_trampoline_arrangement(function, mutants, class_name):
        declarations, methods, assignments, names = arrange(function, mutants, class_name)
        if _kernel(function):
            trampoline = methods[0]
            kept = [d for d in trampoline.decorators if not _is_njit(d)]
            methods = [trampoline.with_changes(decorators=kept), *methods[1:]]
        return declarations, methods, assignments, names

    visitor._skip_node_and_children = skip_node_and_children
    file_mutation.function_trampoline_arrangement = function_trampoline_arrangement


if __name__ == "__main__":
    if sys.argv[1:2] == ["--njit"]:
        del sys.argv[1]
        mutate_njit_kernels()
    link_installed_packages()
    sys.exit(mutmut.__main__.cli())
