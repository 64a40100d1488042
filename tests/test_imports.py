"""The import graph of ``panama/``: no cycle (lazy imports included), and every package imports
only the layers below it (utils -> keys -> maps -> data -> planning -> wireless -> viz -> mapf ->
env -> models -> pretrained -> training -> deploy -> evaluation -> integrations; ``mapf``, the
classical planners, sits below training, whose demonstrations use it; ``pretrained``, the
shipped policies, is a file registry below the training that loads them). Above every layer sit
the command entry points (``python -m panama.train`` ...), which nothing imports.

The graph is read from the source with ``ast``, so it also sees imports inside functions and under
``TYPE_CHECKING``: a cycle held together by a lazy import still fails here.
"""

from __future__ import annotations

import ast
from pathlib import Path

PANAMA = Path(__file__).resolve().parents[1] / "panama"
# Lower layers first; a package may import itself and any package before it.
LAYERS = (
    "utils",
    "keys",
    "maps",
    "data",
    "planning",
    "wireless",
    "viz",
    "mapf",
    "env",
    "models",
    "pretrained",
    "training",
    "deploy",
    "evaluation",
    "integrations",
)
# Top-level command modules (``python -m panama.<name>``): they may import any layer, none may
# import them.
ENTRY_POINTS = ("evaluate", "export", "imitate", "train")


def _module_names() -> dict[str, Path]:
    """Dotted module name -> file, for every module and package of ``panama``."""
    names = {}
    for file in PANAMA.rglob("*.py"):
        parts = list(file.relative_to(PANAMA.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = file
    return names


def _imported(module: str, file: Path) -> set[str]:
    """Dotted names each import statement of ``file`` mentions (relative imports resolved)."""
    package = module if file.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(file.read_text(), str(file))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)  # submodules
    return found


def import_graph() -> dict[str, set[str]]:
    """Module -> the ``panama`` modules it imports, with the packages whose ``__init__`` an import
    runs (a module's own enclosing packages are left out: they are already importing)."""
    names = _module_names()
    graph: dict[str, set[str]] = {}
    for module, file in names.items():
        parts = module.split(".")
        enclosing = {".".join(parts[:k]) for k in range(1, len(parts) + 1)}
        targets: set[str] = set()
        for name in _imported(module, file):
            pieces = name.split(".")
            targets.update(
                prefix
                for k in range(1, len(pieces) + 1)
                if (prefix := ".".join(pieces[:k])) in names and prefix not in enclosing
            )
        graph[module] = targets
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle as [a, b, ..., a], or [] when the graph is acyclic."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str]:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return []

    for start in sorted(graph):
        if start not in state and (cycle := visit(start)):
            return cycle
    return []


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


def test_the_graph_sees_imports_inside_functions():
    graph = import_graph()
    # policies.py imports the env rollout inside a function (torch only when an env runs).
    assert "panama.evaluation.rollout" in graph["panama.evaluation.policies"]
    # the package imports the runner and its config for type checkers only
    assert {"panama.evaluation.runner", "panama.evaluation.config"} <= graph["panama.evaluation"]


def test_find_cycle_reports_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) == []


def test_panama_has_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert not cycle, "import cycle: " + " -> ".join(cycle)


def test_mapf_imports_neither_evaluation_nor_training():
    graph = import_graph()
    used = {t for m, ts in graph.items() if m.startswith("panama.mapf") for t in ts}
    assert used, "no imports found for panama.mapf"
    assert not sorted(t for t in used if t.startswith(("panama.evaluation", "panama.training")))


def test_packages_import_only_lower_layers():
    upward = sorted(
        f"{module} -> {target}"
        for module, targets in import_graph().items()
        for target in targets
        if (src := _layer(module)) and (dst := _layer(target))
        if LAYERS.index(dst) > LAYERS.index(src)
    )
    assert not upward, upward


def test_every_package_and_module_of_panama_has_a_layer_or_is_an_entry_point():
    names = {m.split(".")[1] for m in _module_names() if m.count(".") >= 1}
    assert names == set(LAYERS) | set(ENTRY_POINTS), sorted(names ^ (set(LAYERS) | set(ENTRY_POINTS)))


def test_nothing_imports_an_entry_point():
    entries = {f"panama.{name}" for name in ENTRY_POINTS}
    importers = sorted(f"{m} -> {t}" for m, ts in import_graph().items() for t in ts & entries)
    assert not importers, importers
