"""The architecture page's picture of the layers, drawn from the code's own imports, and its check.

The picture (docs/images/architecture.svg) is the import graph between the testbed's parts: each
subpackage (``testbed/coverage``, ``testbed/runtime``, ...) and each top-level module
(``testbed/runner.py``, ``testbed/cli.py``, ...) is one node; SPLIT names the few modules shown
apart from their package. The graph is read from the source with ``ast``, without importing
the package. An import inside a function (a lazy import) is an edge too, drawn dashed (unless the
module calls that function itself at import, as ``testbed/sim/world.py`` imports pybullet).

Layers come from the graph: a node sits one layer above the highest node it imports at module
level (lazy imports may point up: that is how the code keeps its import-time graph acyclic).
Bands come from the marks (MARKS: which modules import pybullet, socket, rerun or subprocess
themselves): a part is in the band of what importing it loads, module by module (sockets: the
protocol and transport band), or, for PyBullet, Rerun and child processes, of what its own
functions import too (the processes and simulator band); with none of them it is pure. The
front ends are the parts that only front ends import (starting from those nothing imports).
The marks are drawn on the nodes: the maths knows nothing of sockets or PyBullet, and
``maths_problems`` (and its test) holds that rule for MATHS. Import cycles between the parts
are listed in the caption and in the JSON; they are not an error.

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
    "front ends (CLI, API, sweeps, tests, the outside agent)",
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
    tree = ast.parse(source)
    called = _called_at_import(tree)

    def visit(node, lazy: bool):
        for child in ast.iter_child_nodes(node):
            inner = lazy or (isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
                             and not (node is tree and getattr(child, "name", None) in called))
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

    visit(tree, False)
    return sorted(set(found))


def _is_main_guard(node) -> bool:
    """``if __name__ == "__main__":`` (not run on import)."""
    return (isinstance(node, ast.If) and isinstance(node.test, ast.Compare)
            and isinstance(node.test.left, ast.Name) and node.test.left.id == "__name__")


def _called_at_import(tree: ast.Module) -> set[str]:
    """The module-level functions the module itself calls at module level (``p = import_pybullet()``;
    not under ``if __name__ == "__main__":``): what they import is imported at import, not lazily."""
    defined = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}
    called = set()

    def visit(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)) or _is_main_guard(child):
                continue
            if isinstance(child, ast.Call) and isinstance(child.func, ast.Name) and child.func.id in defined:
                called.add(child.func.id)
            visit(child)

    visit(tree)
    return called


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


def _closure(edges: dict[str, set[str]], starts) -> set[str]:
    """Everything reachable from ``starts`` (themselves included)."""
    seen, todo = set(starts), list(starts)
    while todo:
        for w in edges.get(todo.pop(), ()):
            if w not in seen:
                seen.add(w)
                todo.append(w)
    return seen


def _packages_of(module: str) -> list[str]:
    """The packages whose ``__init__`` runs before a module does, and the module: a.b.c ->
    [a.b, a.b.c] (the top package, ``testbed``, left out)."""
    parts = module.split(".")
    return [".".join(parts[:n]) for n in range(2, len(parts) + 1)]


@dataclass
class ModuleGraph:
    """The imports between the package's modules, and the marks each module imports itself."""
    eager: dict[str, set[str]]      # module -> modules it loads at import (its packages' inits too)
    lazy: dict[str, set[str]]       # module -> modules its functions import
    marks: dict[str, set[str]]      # module -> MARKS it imports (at module level or in a function)

    def loads(self, starts) -> set[str]:
        """What importing ``starts`` loads."""
        return _closure(self.eager, starts)

    def marks_of(self, mods) -> set[str]:
        return {m for x in mods for m in self.marks.get(x, ())}


def module_graph(found: list[Import], known) -> ModuleGraph:
    eager, lazy, marks = defaultdict(set), defaultdict(set), defaultdict(set)
    for mod in known:
        eager[mod].update(p for p in _packages_of(mod)[:-1])
    for i in found:
        top = i.target.split(".")[0]
        if top in MARKS:
            marks[i.module].add(top)
        if i.target in known:
            (lazy if i.lazy else eager)[i.module].update(p for p in _packages_of(i.target) if p != i.module)
    return ModuleGraph(dict(eager), dict(lazy), dict(marks))


def graph(found: list[Import] | None = None, known=None) -> dict:
    """The picture's content: nodes (with layer, band and marks), edges, cycles. ``found`` and
    ``known`` (the imports and the package's module names) default to the package's source."""
    known = set(modules()) if known is None else set(known)
    found = scan() if found is None else found
    mg = module_graph(found, known)
    members = defaultdict(set)
    for mod in known | {i.module for i in found}:
        if (n := node_of(mod)) is not None:
            members[n].add(mod)
    nodes = sorted(members)

    marks: dict[str, dict[str, bool]] = defaultdict(dict)     # node -> mark -> in functions only
    kinds: dict[tuple[str, str], bool] = {}                    # (from, to) -> in functions only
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
    every, eager = defaultdict(set), defaultdict(set)
    for (a, b), lazy in kinds.items():
        every[a].add(b)
        if not lazy:
            eager[a].add(b)

    # Layers: the longest path over the module-level imports (were there a cycle among them, its
    # parts would share a layer).
    comps = _sccs(nodes, eager)
    comp_of = {v: k for k, c in enumerate(comps) for v in c}
    layer_of_comp: dict[int, int] = {}

    def comp_layer(k: int) -> int:
        if k not in layer_of_comp:
            below = {comp_of[w] for v in comps[k] for w in eager[v]} - {k}
            layer_of_comp[k] = 1 + max((comp_layer(b) for b in below), default=-1)
        return layer_of_comp[k]

    layer = {v: comp_layer(comp_of[v]) for v in nodes}

    # Bands. What importing a part loads decides (sockets: the protocol and transport band); what
    # its own functions import too, for the simulator, Rerun and child processes (imported in
    # functions so that the processes which need none of them do not load them).
    band = {}
    for v in sorted(nodes, key=layer.get):
        loaded = mg.marks_of(mg.loads(members[v]))
        run = mg.marks_of(mg.loads(members[v] | {t for m in members[v] for t in mg.lazy.get(m, ())}))
        touched = loaded | {m for m in run if MARK_BAND[m] == PROCESSES}
        band[v] = max([MARK_BAND[m] for m in touched] + [band[w] for w in eager[v] if w in band], default=PURE)
    # Front ends: the parts that only front ends import (a part nothing imports to begin with),
    # and that import parts themselves (a leaf, like exit_codes, stays where its marks put it).
    importers = defaultdict(set)
    for a in nodes:
        for b in every[a]:
            importers[b].add(a)
    front: set[str] = set()
    while True:
        more = {v for v in nodes if v not in front and every[v] and importers[v] <= front}
        if not more:
            break
        front |= more
    for v in front:
        band[v] = FRONT
    by_layer = defaultdict(list)
    for v in nodes:
        by_layer[layer[v]].append(v)
    return {
        "command": COMMAND,
        "bands": [{"name": name, "nodes": [v for v in nodes if band[v] == b]} for b, name in enumerate(BANDS)],
        "layers": [by_layer[k] for k in sorted(by_layer)],
        "edges": sorted([a, b, "lazy" if lazy else "import"] for (a, b), lazy in kinds.items()),
        "marks": {v: sorted(m + (" (in functions)" if lazy else "") for m, lazy in marks[v].items())
                  for v in nodes if marks[v]},
        "cycles": cycles(every),
        "module_level_cycles": [c for c in comps if len(c) > 1],
    }


# --- the rule: the maths knows nothing of sockets, PyBullet or Rerun ---------------------------

#: The maths: packages (and modules) that neither they nor what they import at module level may
#: import a mark of FORBIDDEN.
MATHS = ("testbed.coverage", "testbed.tracking", "testbed.slam", "testbed.estimation", "testbed.robot",
         "testbed.control", "testbed.plugin.types")
FORBIDDEN = ("pybullet", "socket", "rerun")


def maths_problems(found: list[Import] | None = None, known=None) -> list[str]:
    """Each module of MATHS that imports a FORBIDDEN module itself (anywhere in it), or loads
    one at import: 'module: what (how)'."""
    known = set(modules()) if known is None else set(known)
    found = scan() if found is None else found
    mg = module_graph(found, known)
    direct = defaultdict(set)
    for i in found:
        if i.target.split(".")[0] in FORBIDDEN:
            direct[i.module].add(f"{i.target} (line {i.line})")
    problems = []
    for mod in sorted(known | set(direct)):
        if not any(mod == m or mod.startswith(m + ".") for m in MATHS):
            continue
        for what in sorted(direct[mod]):
            problems.append(f"{mod}: imports {what}")
        for via in sorted(mg.loads({mod}) - {mod}):
            for what in sorted(direct[via]):
                problems.append(f"{mod}: loads {via}, which imports {what}")
    return problems


# --- the picture -------------------------------------------------------------------------------

BAND_COLOURS = ("#e8f4ea", "#e6eef8", "#fbeee0", "#f1e9f7")
BAND_EDGES = ("#2f7d44", "#2f62a3", "#b5651d", "#71479c")
MARK_COLOURS = {"pybullet": "#c0392b", "socket": "#1f5fa8", "rerun": "#8e44ad", "subprocess": "#9a6a00"}
LAZY_COLOUR = "#d35400"
FONT = "DejaVu Sans"
#: Sizes in inches: a character of a label, a box's height, the least gap between boxes, a row,
#: the gap between bands, the column of the band names on the left, the nodes' span.
CHAR_W, BOX_H, GAP, ROW_H, BAND_GAP, LEFT, SPAN = 0.088, 0.5, 0.3, 0.9, 0.3, 2.9, 15.5


def label(node: str) -> str:
    """How the picture names a part: ``coverage/``, ``runner.py``, ``control/base.py``."""
    parts = node.split(".")[1:]
    if len(parts) == 1 and (PACKAGE / parts[0]).is_dir():
        return parts[0] + "/"
    return "/".join(parts) + ".py"


def _band_of(g: dict) -> dict[str, int]:
    return {v: b for b, band in enumerate(g["bands"]) for v in band["nodes"]}


def _mark_text(marks: list[str]) -> str:
    return "  ".join(m.split()[0] + ("*" if " " in m else "") for m in marks)


def box_width(g: dict, v: str) -> float:
    return 0.3 + CHAR_W * max(len(label(v)), 0.8 * len(_mark_text(g["marks"].get(v, []))))


def rows(g: dict) -> list[tuple[int, list[str]]]:
    """The picture's rows, bottom to top: (band, its nodes). Within a band a node sits a row
    above the highest node of its band that it imports at module level."""
    band = _band_of(g)
    eager = defaultdict(set)
    for a, b, kind in g["edges"]:
        if kind == "import":
            eager[a].add(b)
    local: dict[str, int] = {}

    def rank(v: str) -> int:
        if v not in local:
            local[v] = 1 + max((rank(w) for w in eager[v] if band[w] == band[v]), default=-1)
        return local[v]

    grouped = defaultdict(list)
    for v in sorted(band):
        grouped[(band[v], rank(v))].append(v)
    return [(key[0], grouped[key]) for key in sorted(grouped)]


def positions(g: dict) -> dict[str, float]:
    """Each node's x (the centre of its box): rows spread over SPAN, then a few sweeps that move
    each node towards the mean x of the parts it imports and that import it, keeping the order
    they give and GAP between boxes (ties by name: the same graph, the same picture)."""
    layout = rows(g)
    w = {v: box_width(g, v) for _, r in layout for v in r}
    neighbours = defaultdict(set)
    for a, b, _ in g["edges"]:
        neighbours[a].add(b)
        neighbours[b].add(a)
    x = {}
    for _, r in layout:
        for i, v in enumerate(r):
            x[v] = SPAN * (i + 0.5) / len(r)

    def place(r: list[str]) -> None:
        want = {v: sum(x[u] for u in sorted(neighbours[v])) / len(neighbours[v]) if neighbours[v] else x[v] for v in r}
        r.sort(key=lambda v: (round(want[v], 6), v))
        at = [want[v] for v in r]
        for i in range(len(r)):              # left to right: no overlap, not past the left edge
            lo = w[r[i]] / 2 if i == 0 else at[i - 1] + (w[r[i - 1]] + w[r[i]]) / 2 + GAP
            at[i] = max(at[i], lo)
        for i in reversed(range(len(r))):    # right to left: not past the right edge
            hi = SPAN - w[r[i]] / 2 if i == len(r) - 1 else at[i + 1] - (w[r[i + 1]] + w[r[i]]) / 2 - GAP
            at[i] = min(at[i], hi)
        for v, a in zip(r, at):
            x[v] = round(a, 6)

    order = [r for _, r in layout]
    for sweep in range(8):
        for r in (order if sweep % 2 else order[::-1]):
            place(r)
    return x


def _style():
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams.update({"svg.hashsalt": "architecture", "svg.fonttype": "none", "font.family": FONT,
                                "path.simplify": False})


def figure(g: dict):
    """The picture as a matplotlib figure."""
    _style()
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Rectangle

    layout = rows(g)
    xs = positions(g)
    marks = g["marks"]
    width = LEFT + SPAN + 0.4
    n_cols = 2
    per_col = -(-len(g["cycles"]) // n_cols)
    caption_h = 1.5 + 0.22 * per_col
    height = caption_h + len(layout) * ROW_H + BAND_GAP * len(g["bands"]) + 0.75

    xy, strips, y = {}, {}, caption_h + BAND_GAP
    for i, (b, r) in enumerate(layout):
        if i and layout[i - 1][0] != b:
            y += BAND_GAP
        strips[b] = (strips.get(b, (y, y))[0], y + ROW_H)
        for v in r:
            xy[v] = (LEFT + xs[v], y + ROW_H / 2)
        y += ROW_H

    fig = plt.figure(figsize=(width, height))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.axis("off")
    ax.text(0.3, height - 0.35, "testbed: its parts and their imports, read from the source", fontsize=15,
            fontweight="bold", va="center")
    for b, (y0, y1) in strips.items():
        ax.add_patch(Rectangle((0.15, y0 - 0.1), width - 0.3, y1 - y0 + 0.2, facecolor=BAND_COLOURS[b],
                               edgecolor="none", zorder=0))
        head, _, tail = g["bands"][b]["name"].partition(" (")
        ax.text(0.3, (y0 + y1) / 2 + 0.13, head, fontsize=11.5, fontweight="bold", color=BAND_EDGES[b], va="center")
        ax.text(0.3, (y0 + y1) / 2 - 0.15, "(" + tail if tail else "", fontsize=9, color=BAND_EDGES[b], va="center")

    band = _band_of(g)
    for a, b, kind in g["edges"]:
        (xa, ya), (xb, yb) = xy[a], xy[b]
        lazy = kind == "lazy"
        if ya == yb:     # the same row: an arc over the boxes between
            start, end, style = (xa, ya + BOX_H / 2), (xb, yb + BOX_H / 2), f"arc3,rad={-0.3 if xa < xb else 0.3}"
        else:
            up = ya < yb
            start, end, style = (xa, ya + (1 if up else -1) * BOX_H / 2), (xb, yb - (1 if up else -1) * BOX_H / 2), "arc3,rad=0"
        ax.add_patch(FancyArrowPatch(
            start, end, arrowstyle="-|>", mutation_scale=8, shrinkA=0, shrinkB=1, connectionstyle=style,
            linestyle=(0, (4, 2.5)) if lazy else "-", linewidth=0.8 if lazy else 0.7,
            color=LAZY_COLOUR if lazy else "#4d4d4d", alpha=0.7 if lazy else 0.45, zorder=1))

    for v, (x, y) in xy.items():
        w = box_width(g, v)
        ax.add_patch(FancyBboxPatch((x - w / 2, y - BOX_H / 2), w, BOX_H, boxstyle="round,pad=0,rounding_size=0.08",
                                    facecolor="white", edgecolor=BAND_EDGES[band[v]], linewidth=1.4, zorder=3))
        ms = marks.get(v, [])
        ax.text(x, y + (0.09 if ms else 0), label(v), fontsize=10, ha="center", va="center", zorder=4,
                fontweight="bold" if label(v).endswith("/") else "normal")
        if ms:   # each mark in its own colour, side by side
            words = [m.split()[0] + ("*" if " " in m else "") for m in ms]
            step = CHAR_W * 0.72
            xm = x - step * (len(" ".join(words)) - 0.5) / 2
            for word, m in zip(words, ms):
                ax.text(xm, y - 0.13, word, fontsize=7.5, ha="left", va="center", zorder=4,
                        color=MARK_COLOURS[m.split()[0]], fontweight="bold")
                xm += step * (len(word) + 1.5)

    # The caption: how to read it, and the cycles.
    yc = caption_h - 0.25
    ax.plot([0.4, 0.9], [yc, yc], color="#4d4d4d", linewidth=1.2)
    ax.text(1.0, yc, "imports at module level (the importer sits above)", fontsize=9.5, va="center")
    ax.plot([5.4, 5.9], [yc, yc], color=LAZY_COLOUR, linewidth=1.2, linestyle=(0, (4, 2.5)))
    ax.text(6.0, yc, "imports inside a function (may point up)", fontsize=9.5, va="center")
    x = 10.0
    ax.text(x, yc, "imports itself:", fontsize=9.5, va="center")
    x += 1.2
    for m, colour in MARK_COLOURS.items():
        ax.text(x, yc, m, fontsize=9.5, va="center", color=colour, fontweight="bold")
        x += 0.25 + 0.09 * len(m)
    ax.text(x, yc, "(* only inside a function)", fontsize=9.5, va="center")
    yc -= 0.3
    ax.text(0.4, yc, "Bold: a subpackage (testbed/NAME/); plain: a module. A band is what importing a part loads (for "
            "PyBullet, Rerun and child processes: what its functions import too); front ends: what only front ends import.",
            fontsize=9.5, va="center")
    yc -= 0.34
    ax.text(0.4, yc, f"Import cycles between parts ({len(g['cycles'])}; each is closed by an import inside a function):",
            fontsize=9.5, va="center", fontweight="bold")
    for k, c in enumerate(g["cycles"]):
        col, line = divmod(k, per_col)
        ax.text(0.6 + col * (width / n_cols), yc - 0.22 * (line + 1), " → ".join(label(v) for v in c),
                fontsize=9, va="center")
    ax.text(width - 0.3, 0.18, f"made by {COMMAND}", fontsize=8.5, ha="right", va="center", color="#777777")
    return fig


def save(g: dict, path: Path) -> None:
    """The picture to ``path`` (SVG or PNG by its suffix), the same bytes for the same graph."""
    import matplotlib.pyplot as plt

    fig = figure(g)
    meta = {"Date": None} if path.suffix == ".svg" else {}
    if path.suffix == ".svg":
        meta["Creator"] = None
    fig.savefig(path, metadata=meta, dpi=110)
    plt.close(fig)


# --- write and check -----------------------------------------------------------------------------


def dumps(g: dict) -> str:
    return json.dumps(g, indent=1, sort_keys=True) + "\n"


def differences(kept: dict, now: dict) -> list[str]:
    """What changed from the kept graph to the one computed now, one line each."""
    out = []

    def nodes(g):
        return {v: (b, band["name"]) for b, band in enumerate(g.get("bands", [])) for v in band["nodes"]}

    def layers(g):
        return {v: k for k, layer in enumerate(g.get("layers", [])) for v in layer}

    kn, nn = nodes(kept), nodes(now)
    out += [f"part added: {v}" for v in sorted(set(nn) - set(kn))]
    out += [f"part removed: {v}" for v in sorted(set(kn) - set(nn))]
    ke = {(a, b): k for a, b, k in kept.get("edges", [])}
    ne = {(a, b): k for a, b, k in now.get("edges", [])}
    out += [f"edge added: {a} -> {b} ({ne[a, b]})" for a, b in sorted(set(ne) - set(ke))]
    out += [f"edge removed: {a} -> {b} ({ke[a, b]})" for a, b in sorted(set(ke) - set(ne))]
    out += [f"edge changed: {a} -> {b}: {ke[a, b]} -> {ne[a, b]}" for a, b in sorted(set(ke) & set(ne)) if ke[a, b] != ne[a, b]]
    kl, nl = layers(kept), layers(now)
    out += [f"layer move: {v}: layer {kl[v]} -> {nl[v]}" for v in sorted(set(kl) & set(nl)) if kl[v] != nl[v]]
    out += [f"band move: {v}: {kn[v][1]!r} -> {nn[v][1]!r}" for v in sorted(set(kn) & set(nn)) if kn[v] != nn[v]]
    km, nm = kept.get("marks", {}), now.get("marks", {})
    out += [f"marks of {v}: {km.get(v, [])} -> {nm.get(v, [])}" for v in sorted(set(km) | set(nm))
            if km.get(v, []) != nm.get(v, [])]
    kc, nc = {tuple(c) for c in kept.get("cycles", [])}, {tuple(c) for c in now.get("cycles", [])}
    out += [f"cycle added: {' -> '.join(c)}" for c in sorted(nc - kc)]
    out += [f"cycle gone: {' -> '.join(c)}" for c in sorted(kc - nc)]
    km, nm = kept.get("module_level_cycles", []), now.get("module_level_cycles", [])
    if km != nm:
        out.append(f"cycles among module-level imports (the parts that share a layer): {km} -> {nm}")
    if not out and dumps(kept) != dumps(now):
        out.append("the kept JSON differs from the graph in another way (its command, bands or format)")
    return out


def write(json_path: Path = JSON, svg_path: Path = SVG) -> dict:
    g = graph()
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(dumps(g), encoding="utf-8")
    save(g, svg_path)
    return g


def check(json_path: Path = JSON, svg_path: Path = SVG, out=sys.stdout) -> int:
    """0 when the kept JSON is the graph of the code now (and the SVG is there), else 1."""
    now = graph()
    try:
        kept = json.loads(json_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        kept = None
    problems = ["no kept graph: " + str(json_path.relative_to(ROOT) if json_path.is_relative_to(ROOT) else json_path)] \
        if kept is None else differences(kept, now)
    if not svg_path.exists():
        problems.append(f"no picture: {svg_path.name}")
    if problems:
        print("The architecture picture is stale:", file=out)
        for p in problems:
            print("  " + p, file=out)
        print(f"Regenerate it with `{COMMAND}` (and commit both files).", file=out)
        return 1
    n_cycles = len(now["cycles"])
    print(f"architecture picture ok: {sum(len(b['nodes']) for b in now['bands'])} parts, {len(now['edges'])} edges, "
          f"{len(now['layers'])} layers, {n_cycles} import cycles", file=out)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write", help="draw docs/images/architecture.svg and keep its graph in architecture.json")
    w.add_argument("--png", type=Path, help="also draw the picture as a PNG here (to look at it)")
    sub.add_parser("check", help="exit 1 (and print what changed) if the kept graph is not the code's")
    args = ap.parse_args(argv)
    if args.cmd == "write":
        g = write()
        if args.png:
            save(g, args.png)
        print(f"wrote {SVG.relative_to(ROOT)} and {JSON.relative_to(ROOT)}")
        return 0
    return check()


if __name__ == "__main__":
    sys.exit(main())
