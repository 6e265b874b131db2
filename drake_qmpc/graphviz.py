"""The block diagram of the closed loop (the paper's Fig. 2, as built) in Graphviz form."""

from __future__ import annotations

import re
from pathlib import Path

DOT_FILE = "quadruped_diagram.dot"
SVG_FILE = "quadruped_diagram.svg"


def canonical_graphviz(text: str) -> str:
    """Graphviz text with Drake's run-dependent system ids renumbered by first appearance,
    so two builds of the same diagram give identical text."""
    mapping: dict[str, str] = {}

    def sub(match: re.Match) -> str:
        prefix, num = match.group(1), match.group(2)
        key = num
        if key not in mapping:
            mapping[key] = str(len(mapping) + 1)
        return prefix + mapping[key]

    text = re.sub(r"\b(s|_|cluster)(\d+)(?=\b|diagram|subsystems|[a-z_])", sub, text)
    # Drake emits the edges in hash order: sort each run of edge lines.
    out, run = [], []
    for line in text.splitlines():
        if "->" in line:
            run.append(line)
            continue
        out.extend(sorted(run))
        run = []
        out.append(line)
    out.extend(sorted(run))
    return "\n".join(out) + "\n"


def DiagramGraphviz(scenario=None) -> str:
    """Canonical Graphviz text of the default closed-loop diagram (one level deep)."""
    from drake_qmpc.diagram import MakeQuadrupedDiagram
    from drake_qmpc.scenario import Scenario

    qd = MakeQuadrupedDiagram(scenario or Scenario(name="closed_loop"))
    return canonical_graphviz(qd.diagram.GetGraphvizString(max_depth=1))


def WriteDiagramFiles(folder: Path) -> tuple[Path, Path | None]:
    """Write the .dot file and, if Graphviz's ``dot`` is installed, the .svg into folder."""
    import shutil
    import subprocess

    folder.mkdir(parents=True, exist_ok=True)
    dot_path = folder / DOT_FILE
    dot_path.write_text(DiagramGraphviz())
    svg_path = None
    if shutil.which("dot"):
        svg_path = folder / SVG_FILE
        subprocess.run(["dot", "-Tsvg", str(dot_path), "-o", str(svg_path)], check=True)
    return dot_path, svg_path
