"""The project's import rules, read from the source with :mod:`ast` (nothing is imported).

Layers, bottom to top; each imports only its own layer and the ones below it:

    0  spaceplane_env (library: models, plant, env, wrappers, faults, allocation)
    1  baselines      (controllers, campaigns, classic policies)
    2  train          (learning)
    3  spaceplane_env.cli (the command line)

A *unit* is a top-level package (``baselines``, ``train``), the command line, or one first-level
module or subpackage of the library (``spaceplane_env.dynamics``, ``spaceplane_env.envs``, ...).
Across units only public names travel: no module path with a ``_private`` part, no imported
``_name`` and no ``module._name`` attribute on an imported module. No import cycle anywhere,
counting imports inside functions too (they still tie the modules together).
"""

from __future__ import annotations

import ast
import functools
from dataclasses import dataclass
from pathlib import Path

PACKAGES = ("spaceplane_env", "baselines", "train")
CLI = "spaceplane_env.cli"


@dataclass(frozen=True)
class Edge:
    source: str  # importing module
    target: str  # imported module
    names: tuple[str, ...]  # names taken from it ("" for a plain ``import``)
    line: int


def module_names(root: Path) -> dict[str, Path]:
    """Dotted module name -> file for every module of :data:`PACKAGES` under ``root``."""
    mods = {}
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join(parts)] = path
    return mods


def _base(module: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    pkg = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    pkg = pkg[: len(pkg) - (node.level - 1)]
    return ".".join(pkg + ([node.module] if node.module else []))


def import_edges(
    root: Path, overrides: dict[str, str] | None = None
) -> tuple[dict[str, Path], list[Edge], list[Edge]]:
    """All project-internal imports under ``root``: ``(modules, edges, attribute uses)``.

    An attribute use ``Edge(source, target, (attr,), line)`` is ``alias.attr`` where ``alias``
    names the imported module ``target``. ``overrides`` maps a file's path relative to ``root``
    to the text to read instead of the file's (the tests break the rules that way).
    """
    mods = module_names(root)
    edges: list[Edge] = []
    attrs: list[Edge] = []
    overrides = overrides or {}
    for module, path in mods.items():
        rel = path.relative_to(root).as_posix()
        e, a = _file_edges(module, path, overrides.get(rel), frozenset(mods))
        edges += e
        attrs += a
    return mods, edges, attrs


@functools.lru_cache(maxsize=4096)
def _file_edges(module: str, path: Path, text: str | None, mods: frozenset[str]):
    """Edges and attribute uses of one file (cached: every file is parsed once per text)."""
    edges: list[Edge] = []
    attrs: list[Edge] = []
    tree = ast.parse(path.read_text() if text is None else text, filename=str(path))
    aliases: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in mods:
                    edges.append(Edge(module, a.name, ("",), node.lineno))
                    if a.asname:
                        aliases[a.asname] = a.name
        elif isinstance(node, ast.ImportFrom):
            base = _base(module, path, node)
            for a in node.names:
                sub = f"{base}.{a.name}"
                if sub in mods:  # ``from pkg import module``
                    edges.append(Edge(module, sub, ("",), node.lineno))
                    aliases[a.asname or a.name] = sub
                elif base in mods:
                    edges.append(Edge(module, base, (a.name,), node.lineno))
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in aliases
        ):
            attrs.append(Edge(module, aliases[node.value.id], (node.attr,), node.lineno))
    return tuple(edges), tuple(attrs)


def layer(module: str) -> int:
    if module == CLI or module.startswith(CLI + "."):
        return 3
    return {"spaceplane_env": 0, "baselines": 1, "train": 2}[module.split(".")[0]]


def unit(module: str) -> str:
    if layer(module) != 0:
        return module.split(".")[0] if layer(module) < 3 else CLI
    return ".".join(module.split(".")[:2])


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def cycles(modules, edges: list[Edge]) -> list[list[str]]:
    """Strongly connected groups of two or more modules (Tarjan), each sorted."""
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for e in edges:
        if e.target != e.source:
            graph[e.source].add(e.target)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def violations(root: Path, overrides: dict[str, str] | None = None) -> list[str]:
    """Every broken rule under ``root``, one readable line each (empty: all rules hold);
    ``overrides`` as for :func:`import_edges`."""
    mods, edges, attrs = import_edges(root, overrides)
    out = []
    for e in edges:
        where = f"{mods[e.source].relative_to(root)}:{e.line}"
        if layer(e.target) > layer(e.source):
            out.append(
                f"{where}: {e.source} (layer {layer(e.source)}) imports {e.target} "
                f"(layer {layer(e.target)}), a layer above it"
            )
        if unit(e.target) != unit(e.source):
            parts = e.target.split(".")
            if any(_private(p) for p in parts):
                out.append(f"{where}: {e.source} imports the private module {e.target}")
            for n in e.names:
                if _private(n):
                    out.append(f"{where}: {e.source} imports the private name {e.target}.{n}")
    for a in attrs:
        if unit(a.target) != unit(a.source) and _private(a.names[0]):
            where = f"{mods[a.source].relative_to(root)}:{a.line}"
            out.append(f"{where}: {a.source} uses the private name {a.target}.{a.names[0]}")
    for group in cycles(mods, edges):
        out.append("import cycle: " + " <-> ".join(group))
    return out
