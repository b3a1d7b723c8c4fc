"""The architecture page's picture of the layers, drawn from the code's own imports, and its check.

The picture (docs/images/architecture.svg) is the import graph between the testbed's parts: each
subpackage (``testbed/coverage``, ``testbed/runtime``, ...) and each top-level module
(``testbed/runner.py``, ``testbed/cli.py``, ...) is one node; SPLIT names the few modules shown
apart from their package. The graph is read from the source with ``ast``, without importing
the package. An import inside a function (a lazy import) is an edge too, drawn dashed.

Layers come from the graph: a node sits one layer above the highest node it imports at module
level (lazy imports may point up: that is how the code keeps its import-time graph acyclic).
A node's band is the most a node reaches at module level (itself and what it imports, and so on)
is allowed to touch: nothing of MARKS ("pure"), sockets ("protocol and transport"), PyBullet,
Rerun or child processes ("processes and simulator"); the nodes that run whole runs, and that no
other part imports at module level, are the front ends. The marks (which parts import
pybullet, socket, rerun or subprocess themselves) are drawn on the nodes: the maths knows
nothing of sockets or PyBullet. Import cycles between the parts are listed in the caption
and in the JSON; they are not an error.

docs/images/architecture.json keeps what the picture shows (nodes, layers, bands, edges, marks,
cycles) and the command that made it; ``check`` computes the graph again and compares.

    python tools/architecture_diagram.py write   # the SVG and its JSON
    python tools/architecture_diagram.py check   # exit 1 (and what changed) if they are stale
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "testbed"
IMAGES_DIR = ROOT / "docs" / "images"
SVG = IMAGES_DIR / "architecture.svg"
JSON = IMAGES_DIR / "architecture.json"
COMMAND = "python tools/architecture_diagram.py write"
CHECK_COMMAND = "python tools/architecture_diagram.py check"

#: Modules drawn as a node of their own, not as part of their package: the value types that
#: the plug-in API, the codec and the estimators share with the built-in controllers.
SPLIT = ("testbed.control.base",)

#: What a part may import itself that the picture marks, and the word it is marked with.
MARKS = {"pybullet": "PyBullet", "socket": "sockets", "rerun": "Rerun", "subprocess": "processes"}

#: The bands, bottom to top.
BANDS = (
    "pure maths and types (no sockets, no PyBullet)",
    "protocol and transport (sockets)",
    "processes and simulator (PyBullet, Rerun, child processes)",
    "front ends (CLI, API, sweeps, tests)",
)
PURE, SOCKETS, PROCESSES, FRONT = range(len(BANDS))
#: The marks that put a node (and whatever imports it at module level) into a band.
MARK_BAND = {"socket": SOCKETS, "pybullet": PROCESSES, "rerun": PROCESSES, "subprocess": PROCESSES}
#: The parts that run a whole run (in-process or the full stack): a part that imports one of
#: them, and that no other part imports at module level, is a front end.
RUNS = ("testbed.runner", "testbed.runtime")


# --- reading the imports ---------------------------------------------------------------------


@dataclass(frozen=True, order=True)
class Import:
    module: str      # the importing module, e.g. testbed.runtime.sim_node
    target: str      # the imported module, e.g. testbed.runner or socket
    lazy: bool       # inside a function
    line: int


def modules(package: Path = PACKAGE) -> dict[str, Path]:
    """Every module of the package by dotted name (a package is its ``__init__``)."""
    found = {}
    for path in sorted(package.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def _resolve(name: str, known: set[str]) -> str:
    """The longest prefix of ``name`` that is a module of the package (else ``name``)."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        if ".".join(parts[:n]) in known:
            return ".".join(parts[:n])
    return name


def imports_of(module: str, source: str, known: set[str], is_package: bool) -> list[Import]:
    """Every import statement of one module, relative ones resolved, inside functions marked lazy.
    ``from pkg import name`` imports ``pkg.name`` when that is a module, else ``pkg``."""
    here = module.split(".") if is_package else module.split(".")[:-1]
    found = []

    def visit(node, lazy: bool):
        for child in ast.iter_child_nodes(node):
            inner = lazy or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                for a in child.names:
                    found.append(Import(module, _resolve(a.name, known), inner, child.lineno))
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = here[:len(here) - (child.level - 1)]
                    name = ".".join(base + ([child.module] if child.module else []))
                else:
                    name = child.module
                for a in child.names:
                    sub = f"{name}.{a.name}"
                    found.append(Import(module, sub if sub in known else _resolve(name, known), inner, child.lineno))
            visit(child, inner)

    visit(ast.parse(source), False)
    return sorted(set(found))


def scan(package: Path = PACKAGE) -> list[Import]:
    """Every import of every module of the package."""
    mods = modules(package)
    known = set(mods)
    found = []
    for name, path in mods.items():
        found += imports_of(name, path.read_text(encoding="utf-8"), known, path.name == "__init__.py")
    return found


def node_of(module: str) -> str | None:
    """The part a module belongs to: its SPLIT entry, its subpackage or itself (a top-level
    module); None for the package's own ``__init__`` and for anything outside the package."""
    for s in SPLIT:
        if module == s or module.startswith(s + "."):
            return s
    parts = module.split(".")
    if parts[0] != PACKAGE.name or len(parts) < 2:
        return None
    return ".".join(parts[:2])


# --- the graph -------------------------------------------------------------------------------


def _sccs(nodes: list[str], edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components (Tarjan), each sorted, in a fixed order."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def strong(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(sorted(comp))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in nodes:
        if v not in index:
            strong(v)
    return sorted(out)


def _shortest_path(edges: dict[str, set[str]], start: str, goal: str) -> list[str] | None:
    """The shortest path start ... goal (breadth first, ties by name), or None."""
    prev, frontier = {start: None}, [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(edges.get(v, ())):
                if w not in prev:
                    prev[w] = v
                    nxt.append(w)
        if goal in prev:
            path = [goal]
            while path[-1] != start:
                path.append(prev[path[-1]])
            return path[::-1]
        frontier = nxt
    return None


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """One shortest cycle through each edge that closes one: [a, b, ..., a], each rotated to
    start at its smallest name, without repeats, sorted."""
    found = set()
    for u in sorted(edges):
        for v in sorted(edges[u]):
            back = _shortest_path(edges, v, u)
            if back is None:
                continue
            ring = [u] + back[:-1]
            i = ring.index(min(ring))
            found.add(tuple(ring[i:] + ring[:i] + [ring[i]]))
    return [list(c) for c in sorted(found, key=lambda c: (len(c), c))]


def _closure(edges: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = {start}, [start]
    while todo:
        for w in edges.get(todo.pop(), ()):
            if w not in seen:
                seen.add(w)
                todo.append(w)
    return seen


def graph(found: list[Import] | None = None) -> dict:
    """The picture's content: nodes (with layer, band and marks), edges, cycles, and the rule
    check (which maths parts reach a mark at module level)."""
    found = scan() if found is None else found
    nodes = sorted({n for i in found if (n := node_of(i.module))} |
                   {n for m in modules() if (n := node_of(m))})
    marks: dict[str, dict[str, bool]] = defaultdict(dict)     # node -> mark -> lazy only
    kinds: dict[tuple[str, str], bool] = {}                    # (from, to) -> lazy only
    for i in found:
        src = node_of(i.module)
        if src is None:
            continue
        top = i.target.split(".")[0]
        if top in MARKS:
            marks[src][top] = marks[src].get(top, True) and i.lazy
        dst = node_of(i.target)
        if dst and dst != src:
            kinds[(src, dst)] = kinds.get((src, dst), True) and i.lazy
    every = defaultdict(set)
    eager = defaultdict(set)
    for (a, b), lazy in kinds.items():
        every[a].add(b)
        if not lazy:
            eager[a].add(b)

    # Layers: longest path over the module-level imports (a cycle among them shares a layer).
    comps = _sccs(nodes, eager)
    comp_of = {v: k for k, c in enumerate(comps) for v in c}
    layer_of_comp: dict[int, int] = {}

    def comp_layer(k: int) -> int:
        if k not in layer_of_comp:
            below = {comp_of[w] for v in comps[k] for w in eager[v]} - {k}
            layer_of_comp[k] = 1 + max((comp_layer(b) for b in below), default=-1)
        return layer_of_comp[k]

    layer = {v: comp_layer(comp_of[v]) for v in nodes}

    # Bands: the strongest mark a node reaches at module level; front ends on top.
    reach = {v: _closure(eager, v) for v in nodes}
    imported = {w for v in nodes for w in eager[v]}
    band = {}
    for v in nodes:
        touched = {m for w in reach[v] for m, lazy in marks[w].items() if not lazy}
        band[v] = max((MARK_BAND[m] for m in touched), default=PURE)
        if v not in imported and v not in RUNS and (every[v] | reach[v]) & set(RUNS):
            band[v] = FRONT
    return {
        "command": COMMAND,
        "bands": list(BANDS),
        "nodes": [{"name": v, "layer": layer[v], "band": band[v],
                   "marks": sorted(m + (" (lazy)" if lazy else "") for m, lazy in marks[v].items())}
                  for v in nodes],
        "edges": sorted([a, b, "lazy" if lazy else "import"] for (a, b), lazy in kinds.items()),
        "cycles": cycles(every),
        "module_level_cycles": [c for c in comps if len(c) > 1],
    }
