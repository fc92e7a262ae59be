"""Perception's modules import one another at the top of the file, with no cycle: no import
waits inside a function for a module that imports its caller (the config and the detector
registry once did)."""

import ast
from pathlib import Path

import ebvs_gym.perception

PACKAGE = Path(ebvs_gym.perception.__file__).parent
NAME = "ebvs_gym.perception"


def imported(node: ast.AST) -> list[str]:
    """The ebvs_gym.perception modules an import statement names."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    elif isinstance(node, ast.ImportFrom) and node.module:
        names = [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
    else:
        return []
    modules = {f"{NAME}.{p.stem}" for p in PACKAGE.glob("*.py")} | {NAME}
    return [n for n in names if n in modules]


def module_imports(path: Path) -> tuple[set[str], list[str]]:
    """(the perception modules ``path`` imports at its top level, the late imports of them:
    those inside a function or class)."""
    tree = ast.parse(path.read_text())
    top: set[str] = set()
    for node in tree.body:  # an `if TYPE_CHECKING:` block runs nothing
        if not isinstance(node, ast.If):
            top.update(imported(node))
    late = [
        f"{path.name}:{node.lineno} imports {name}"
        for outer in ast.walk(tree)
        if isinstance(outer, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
        for node in ast.walk(outer)
        for name in imported(node)
    ]
    return top, late


def test_no_late_imports_and_no_cycle_among_perceptions_modules():
    graph, late = {}, []
    for path in sorted(PACKAGE.glob("*.py")):
        name = NAME if path.stem == "__init__" else f"{NAME}.{path.stem}"
        graph[name], found = module_imports(path)
        late += found
    assert not late
    assert graph[f"{NAME}.config"] >= {f"{NAME}.detectors"}  # it asks the registry's names

    done: set[str] = set()

    def visit(module: str, path: tuple[str, ...]) -> None:
        assert module not in path, " -> ".join((*path, module))
        if module in done:
            return
        for dependency in graph.get(module, ()):
            visit(dependency, (*path, module))
        done.add(module)

    for module in graph:
        visit(module, ())
