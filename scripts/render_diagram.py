#!/usr/bin/env python3
"""Regenerate docs/architecture/quadruped_diagram.{dot,svg} from the current code.

Run after changing the diagram's systems, ports or wiring: tests/test_diagram.py checks that
the committed .dot has the diagram's structure (systems, named ports, connections; the text
itself differs between Drake releases). Needs Graphviz's `dot` for the SVG (Debian: graphviz).
"""

from pathlib import Path

from drake_qmpc.graphviz import DRAWINGS_DIR, WriteDiagramFiles

if __name__ == "__main__":
    dot, svg = WriteDiagramFiles(Path(__file__).resolve().parent.parent / DRAWINGS_DIR)
    print(f"wrote {dot}" + (f" and {svg}" if svg else " (install graphviz for the SVG)"))
