"""The package's structure: which module imports which, by layer, drawn and counted.

    python scripts/structure.py [--out docs/architecture/structure] [--package drake_qmpc]

Walks every ``import`` of every module of the package (module level and inside functions),
keeps the imports of the package's own modules, groups the modules by layer and writes a
Graphviz drawing (``<out>.dot``, and ``<out>.svg`` if Graphviz's ``dot`` is installed). It prints
the drawing's figures: modules, import arrows, import circles (strongly connected components),
arrows running back up the layers, and function-local imports. ``tests/test_layers.py`` holds
the package to the same rules.

The layers, lowest first: a module may import only from its own layer or the ones below.
"""

from __future__ import annotations

import argparse
import ast
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

#: The layers, lowest first: (name, module prefixes). A module belongs to the first layer
#: one of whose prefixes it equals or starts with (``prefix.``).
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("errors", ("errors", "signals")),
    ("core", ("core",)),
    ("yaml", ("yaml_schema",)),
    ("robots", ("robots",)),
    ("systems", ("systems",)),
    ("scenario", ("scenario",)),
    ("diagram", ("diagram", "simulate")),
    ("run", ("run",)),
    ("studies", ("studies",)),
    ("tools", ("graphviz",)),
    ("cli", ("cli", "__init__", "__main__")),
)


@dataclass
class Structure:
    """The import graph of a package."""

    package: str
    # Module name (without the package prefix; "core.so3") -> its layer index.
    layer: dict[str, int] = field(default_factory=dict)
    # (importer, imported, line, inside a function) for each import of a package module.
    edges: list[tuple[str, str, int, bool]] = field(default_factory=list)
    # Module -> the top-level names it imports from outside the package (e.g. "pydrake.systems").
    external: dict[str, set[str]] = field(default_factory=dict)
    # (module, line) of each function-local import (of anything).
    local_imports: list[tuple[str, int]] = field(default_factory=list)

    @property
    def arrows(self) -> set[tuple[str, str]]:
        """The distinct (importer, imported) pairs."""
        return {(a, b) for a, b, _, _ in self.edges if a != b}

    def upward(self) -> list[tuple[str, str]]:
        """The arrows from a lower layer to a higher one."""
        return sorted((a, b) for a, b in self.arrows if self.layer[b] > self.layer[a])

    def circles(self) -> list[list[str]]:
        """The import circles: strongly connected components of more than one module."""
        graph: dict[str, set[str]] = {m: set() for m in self.layer}
        for a, b in self.arrows:
            graph[a].add(b)
        index: dict[str, int] = {}
        low: dict[str, int] = {}
        stack: list[str] = []
        on_stack: set[str] = set()
        found: list[list[str]] = []

        def visit(v: str) -> None:  # Tarjan's algorithm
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
                component = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.append(w)
                    if w == v:
                        break
                if len(component) > 1:
                    found.append(sorted(component))

        sys.setrecursionlimit(max(1000, 10 * len(graph)))
        for v in sorted(graph):
            if v not in index:
                visit(v)
        return found


def layer_of(module: str, layers=LAYERS) -> int:
    """The index in ``layers`` of a module name (without the package prefix)."""
    for i, (_, prefixes) in enumerate(layers):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    raise ValueError(f"module {module!r} is in none of the layers of scripts/structure.py")


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts.pop()
    return ".".join(parts)


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    """The absolute name an ``ImportFrom`` names (relative imports resolved)."""
    if not node.level:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def read_structure(package_dir: Path, layers=LAYERS) -> Structure:
    """The import graph of the package in ``package_dir`` (a folder with ``__init__.py``)."""
    package = package_dir.name
    s = Structure(package=package)
    modules = {}
    for path in sorted(package_dir.rglob("*.py")):
        name = _module_name(path, package_dir)
        modules[name] = path
        s.layer[name] = layer_of(name, layers)
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        inside = _function_lines(tree)
        s.external[name] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets = [(a.name, None) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(f"{package}.{name}", path.name == "__init__.py", node)
                targets = [(base, a.name) for a in node.names]
            else:
                continue
            local = node.lineno in inside
            if local:
                s.local_imports.append((name, node.lineno))
            for target, member in targets:
                if target != package and not target.startswith(package + "."):
                    s.external[name].add(target)
                    continue
                own = _own_module(target, member, package, modules)
                if own is not None:
                    s.edges.append((name, own, node.lineno, local))
    return s


def _own_module(target: str, member: str | None, package: str, modules: dict) -> str | None:
    """The package module an import names (``from pkg.sub import mod`` names ``sub.mod``)."""
    rel = target[len(package) + 1:] if target != package else "__init__"
    if member is not None:
        candidate = f"{rel}.{member}" if rel != "__init__" else member
        if candidate in modules:
            return candidate
    return rel if rel in modules else None


def _function_lines(tree: ast.AST) -> set[int]:
    """The lines of the module that lie inside a function body."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            lines.update(range(node.body[0].lineno, (node.end_lineno or node.lineno) + 1))
    return lines


def figures(s: Structure) -> dict[str, int]:
    """The drawing's figures."""
    return {"modules": len(s.layer), "arrows": len(s.arrows), "circles": len(s.circles()),
            "modules_in_circles": sum(len(c) for c in s.circles()),
            "upward_arrows": len(s.upward()), "function_local_imports": len(s.local_imports)}


def to_dot(s: Structure, layers=LAYERS) -> str:
    """A Graphviz drawing of the layers, lowest at the bottom: one box per layer listing its
    modules, one arrow per pair of layers with the number of imports along it; arrows
    running back up, and circles within a layer, drawn in red."""
    circle_of = {m for c in s.circles() for m in c}
    counts: dict[tuple[int, int], int] = {}
    for a, b in s.arrows:
        key = (s.layer[a], s.layer[b])
        counts[key] = counts.get(key, 0) + 1
    out = ["digraph structure {", "  rankdir=TB; node [shape=box, fontsize=10, "
           "fontname=Helvetica]; edge [fontsize=9, fontname=Helvetica];"]
    for i, (name, _) in enumerate(layers):
        members = sorted(m for m, k in s.layer.items() if k == i)
        if not members:
            continue
        rows, row = [], []
        for m in members:
            row.append(m.split(".", 1)[-1])
            if sum(len(r) + 2 for r in row) > 60:
                rows.append(", ".join(row))
                row = []
        rows += [", ".join(row)] if row else []
        inner = counts.get((i, i), 0)
        red = any(m in circle_of for m in members)
        body = "\\n".join(rows)
        out.append(f'  L{i} [label="{name} ({len(members)} modules, {inner} imports within)'
                   f'\\n{body}"' + (", color=red, penwidth=2" if red else "") + "];")
    for (a, b), n in sorted(counts.items()):
        if a != b:
            up = b > a
            out.append(f'  L{a} -> L{b} [label="{n}"' + (", color=red, penwidth=2, "
                       "constraint=false" if up else "") + "];")
    out.append("}")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--package", default=str(Path(__file__).resolve().parent.parent
                                                 / "drake_qmpc"))
    parser.add_argument("--place", metavar="LAYER=MODULE", action="append", default=[],
                        help="put a module the layers do not name into a layer (e.g. to "
                        "count an older tree)")
    parser.add_argument("--out", default=None,
                        help="write <out>.dot (and <out>.svg with Graphviz's dot)")
    args = parser.parse_args(argv)
    layers = [(name, list(prefixes)) for name, prefixes in LAYERS]
    for item in args.place:
        layer, _, module = item.partition("=")
        next(p for name, p in layers if name == layer).append(module)
    s = read_structure(Path(args.package), tuple((n, tuple(p)) for n, p in layers))
    for key, value in figures(s).items():
        print(f"{key}: {value}")
    for c in s.circles():
        print("circle:", " <-> ".join(c))
    for a, b in s.upward():
        print(f"upward: {a} -> {b}")
    if args.out:
        dot = Path(args.out).with_suffix(".dot")
        dot.parent.mkdir(parents=True, exist_ok=True)
        dot.write_text(to_dot(s, layers))
        if shutil.which("dot"):
            subprocess.run(["dot", "-Tsvg", str(dot), "-o", str(dot.with_suffix(".svg"))],
                           check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
