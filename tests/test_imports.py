"""The package's imports point one way: no module imports itself back through others.

The graph is built from each module's source with ``ast`` rather than by importing it, so the test is quick and
sees imports that only run on some paths. Every ``import`` and ``from ... import`` counts, at module level and
inside functions alike: an import deferred into a function (as ``cli`` does to keep ``--help`` fast) still ties
the two modules together, and a cycle through it is a layering mistake that only shows later. Imports under
``if TYPE_CHECKING:`` do not count: they never run, and a model naming its config in an annotation while the
config holds the model's own config is no layering fault. An edge goes to the module imported, or, for
``from package import name``, to ``package.name`` when that is a module and to the package otherwise. A
package's ``__init__`` is its own node, so re-exporting names from submodules is not a cycle by itself.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import physlearn

PACKAGE_DIR = Path(physlearn.__file__).resolve().parent
ROOT = PACKAGE_DIR.name


def module_names() -> dict[str, Path]:
    """Each module of the package by dotted name (a package by its own name, not ``.__init__``)."""
    modules = {}
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        parts = (ROOT, *path.relative_to(PACKAGE_DIR).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    return modules


def imported_modules(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules that ``name`` imports anywhere in its source."""
    is_package = path.name == "__init__.py"
    package = name if is_package else name.rpartition(".")[0]
    found = set()
    tree = ast.parse(path.read_text(), filename=str(path))
    type_only = {id(inner) for node in ast.walk(tree) if is_type_checking_block(node) for inner in ast.walk(node)}
    for node in ast.walk(tree):
        if id(node) in type_only:
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join([*base, node.module] if node.module else base)
            else:
                source = node.module or ""
            targets = [f"{source}.{alias.name}" for alias in node.names]
            targets = [t if t in modules else source for t in targets]
        else:
            continue
        for target in targets:
            # ``import a.b.c`` binds ``a`` but runs ``a.b.c``: the edge goes to the deepest module named.
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def is_type_checking_block(node: ast.AST) -> bool:
    """``if TYPE_CHECKING:`` (or ``typing.TYPE_CHECKING``), whose imports only a type checker runs."""
    if not isinstance(node, ast.If):
        return False
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


@functools.cache
def import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports (built once a session; callers must not change it)."""
    modules = module_names()
    return {name: imported_modules(name, path, modules) for name, path in modules.items()}


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each as one cycle through them."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return [one_cycle(graph, set(component)) for component in components]


def one_cycle(graph: dict[str, set[str]], component: set[str]) -> list[str]:
    """A shortest path from the component's first module back to itself, inside the component."""
    start = min(component)
    paths = {start: [start]}
    frontier = [start]
    while frontier:
        following = []
        for node in frontier:
            for nxt in sorted(graph[node] & component):
                if nxt == start:
                    return [*paths[node], start]
                if nxt not in paths:
                    paths[nxt] = [*paths[node], nxt]
                    following.append(nxt)
        frontier = following
    raise AssertionError(f"{sorted(component)} is not strongly connected")


def test_the_finder_names_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycles(graph) == [["a", "b", "c", "a"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_function_level_imports_but_not_type_only_ones():
    graph = import_graph()
    # cli/train.py imports the active config inside its command; relational.py names ModelConfig only for types.
    assert "physlearn.training.active_config" in graph["physlearn.cli.train"]
    assert "physlearn.models.config" not in graph["physlearn.models.relational"]
    assert "physlearn.world.layout" in graph["physlearn.models.relational"]


def test_no_import_cycle():
    cycles = find_cycles(import_graph())
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(cycle) for cycle in cycles)


def package_of(module: str) -> str:
    """``physlearn.training.loop`` -> ``training``; a top-level module (``physlearn.runs``) is its own layer."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


#: Package imports that point down-to-up, each closing a package cycle: none since issue 22 (the SB3 wrapper's
#: predictor signal moved to ``training.predictor_reward``, Ray's session to the shared ``physlearn.ray_session``).
#: The test fails on any package cycle; a listed one that goes away must be deleted here.
UPWARD_IMPORTS: set[tuple[str, str]] = set()


def package_graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for module, targets in import_graph().items():  # read only: the graph is cached
        layer = package_of(module)
        graph.setdefault(layer, set()).update(package_of(t) for t in targets if package_of(t) != layer)
    return graph


def test_packages_form_layers_but_for_the_known_upward_imports():
    graph = package_graph()
    still_there = {(a, b) for a, b in UPWARD_IMPORTS if b in graph.get(a, set())}
    assert still_there == UPWARD_IMPORTS, (
        f"no longer imported, drop from UPWARD_IMPORTS: {UPWARD_IMPORTS - still_there}"
    )
    for a, b in UPWARD_IMPORTS:
        graph[a].discard(b)
    cycles = find_cycles(graph)
    assert not cycles, "package cycles:\n" + "\n".join(" -> ".join(cycle) for cycle in cycles)
    assert "evaluation" not in graph["training"], "training must not import evaluation (evaluation reads training)"
