"""The block diagram of the closed loop (the paper's Fig. 2, as built) in Graphviz form.

The committed ``docs/architecture/quadruped_diagram.dot`` is Drake's rendering, kept for the
reader (and the SVG). What tests compare is its *structure* (:class:`DiagramStructure`: the
systems, their named ports, the connections), not the text, which differs between Drake
releases: Drake 1.58's ``MultibodyPlant`` has ports (``surface_speeds``,
``surface_displacements``) that 1.51's has not, and shifts the indices that the edges are
written with.
"""

from __future__ import annotations

import html
import re
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.systems.framework import InputPortIndex

from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.scenario import Scenario

#: Where the block drawings are committed, relative to the repository's root (the scenario
#: files have ``diagrams/`` to themselves).
DRAWINGS_DIR = Path("docs") / "architecture"
DOT_FILE = "quadruped_diagram.dot"
SVG_FILE = "quadruped_diagram.svg"

Connection = tuple[str, str, str, str]  # (source system, output port, sink system, input port)


@dataclass(frozen=True)
class DiagramStructure:
    """The systems of a diagram (one level deep), their named ports and the connections.

    Attributes:
        systems: system name -> its class (``module.Class`` for Python systems, Drake's
            ``Class`` for Drake's own, as Drake's Graphviz writes it).
        inputs: system name -> its input port names, in port order.
        outputs: system name -> its output port names, in port order.
        connections: (source system, output port, sink system, input port), by name.
    """

    systems: dict[str, str]
    inputs: dict[str, tuple[str, ...]]
    outputs: dict[str, tuple[str, ...]]
    connections: frozenset[Connection] = field(default_factory=frozenset)

    def drake_systems(self) -> list[str]:
        """Names of the systems whose class is Drake's (not a Python class of this project)."""
        return [name for name, kind in self.systems.items() if "." not in kind]

    def without_unconnected_ports(self, systems: list[str]) -> DiagramStructure:
        """This structure with the unconnected ports of ``systems`` left out.

        Used for Drake's own systems, whose port sets change between Drake releases while the
        ports this project wires stay.
        """
        used_in = {(dst, port) for _, _, dst, port in self.connections}
        used_out = {(src, port) for src, port, _, _ in self.connections}
        inputs, outputs = dict(self.inputs), dict(self.outputs)
        for name in systems:
            inputs[name] = tuple(p for p in inputs.get(name, ()) if (name, p) in used_in)
            outputs[name] = tuple(p for p in outputs.get(name, ()) if (name, p) in used_out)
        return DiagramStructure(dict(self.systems), inputs, outputs, self.connections)

    def differences(self, other: DiagramStructure) -> list[str]:
        """What differs from ``other``, one readable line per difference (empty if equal)."""
        lines = []
        for name in sorted(self.systems.keys() - other.systems.keys()):
            lines.append(f"system {name!r} ({self.systems[name]}) only in the first")
        for name in sorted(other.systems.keys() - self.systems.keys()):
            lines.append(f"system {name!r} ({other.systems[name]}) only in the second")
        for name in sorted(self.systems.keys() & other.systems.keys()):
            if self.systems[name] != other.systems[name]:
                lines.append(f"system {name!r}: class {self.systems[name]} != "
                             f"{other.systems[name]}")
            for kind, mine, theirs in (("input", self.inputs, other.inputs),
                                       ("output", self.outputs, other.outputs)):
                a, b = mine.get(name, ()), theirs.get(name, ())
                if a != b:
                    lines.append(f"system {name!r}: {kind} ports {list(a)} != {list(b)}")
        for c in sorted(self.connections - other.connections):
            lines.append("connection {}.{} -> {}.{} only in the first".format(*c))
        for c in sorted(other.connections - self.connections):
            lines.append("connection {}.{} -> {}.{} only in the second".format(*c))
        return lines


def _class_name(system) -> str:
    cls = type(system)
    if cls.__module__.split(".")[0] == "pydrake":
        return cls.__name__  # Drake writes its own classes without namespace or scalar type
    return f"{cls.__module__}.{cls.__qualname__}"


def diagram_structure(diagram) -> DiagramStructure:
    """The structure of a Drake ``Diagram``, read from its API (one level deep)."""
    systems, inputs, outputs = {}, {}, {}
    for system in diagram.GetSystems():
        name = system.get_name()
        systems[name] = _class_name(system)
        inputs[name] = tuple(system.get_input_port(i).get_name()
                             for i in range(system.num_input_ports()))
        outputs[name] = tuple(system.get_output_port(i).get_name()
                              for i in range(system.num_output_ports()))
    if diagram.num_output_ports():
        raise ValueError(f"diagram {diagram.get_name()!r} exports output ports: "
                         "diagram_structure reads diagrams that export inputs only")
    connections = {
        (src.get_name(), src.get_output_port(int(out)).get_name(),
         dst.get_name(), dst.get_input_port(int(inp)).get_name())
        for (dst, inp), (src, out) in diagram.connection_map().items()}
    if diagram.num_input_ports():
        # The diagram's own input ports, as the outputs of one block (Drake's Graphviz
        # draws them so).
        names = tuple(diagram.get_input_port(i).get_name()
                      for i in range(diagram.num_input_ports()))
        systems[INPUTS_BLOCK], inputs[INPUTS_BLOCK], outputs[INPUTS_BLOCK] = \
            INPUTS_BLOCK, (), names
        for i, name in enumerate(names):
            for dst, inp in diagram.GetInputPortLocators(InputPortIndex(i)):
                connections.add((INPUTS_BLOCK, name, dst.get_name(),
                                 dst.get_input_port(int(inp)).get_name()))
    return DiagramStructure(systems, inputs, outputs, frozenset(connections))


#: The name (and class) of the block of a diagram's exported input ports.
INPUTS_BLOCK = "input ports"


_NODE = re.compile(r"^(s\d+) \[shape=none.*?^>\];$", re.S | re.M)
_HEADER = re.compile(r"<B>(.*?)</B><BR/>\s*name=(.*?)\s*</TD>", re.S)
_PORT = re.compile(r'<TD PORT="([uy])(\d+)"[^>]*>(.*?)</TD>', re.S)
_EDGE = re.compile(r"^(s\d+):y(\d+):e -> (s\d+):u(\d+):w$")
_IN_NODE = re.compile(r"^(s\d+in) \[shape=none.*?^>\];$", re.S | re.M)
_IN_PORT = re.compile(r'<TD BORDER="1" PORT="(\d+)">(.*?)</TD>', re.S)
_IN_EDGE = re.compile(r"^(s\d+in):(\d+):e -> (s\d+):u(\d+):w \[color=blue\];$")


def parse_graphviz(text: str) -> DiagramStructure:
    """The structure of a diagram from Drake's ``GetGraphvizString(max_depth=1)`` text.

    Raises:
        ValueError: the text holds a block or an edge this reader does not know (so that a
            change of Drake's format fails loudly instead of reading as an empty diagram).
    """
    systems, inputs, outputs, ids = {}, {}, {}, {}
    for node in _NODE.finditer(text):
        header = _HEADER.search(node.group(0))
        if header is None:
            raise ValueError(f"Graphviz block {node.group(1)} has no class and name")
        kind, name = html.unescape(header.group(1)), html.unescape(header.group(2))
        ports = {"u": {}, "y": {}}
        for side, index, label in _PORT.findall(node.group(0)):
            label = html.unescape(re.sub(r"<[^>]*>", "", label)).strip()
            if label:  # an empty cell pads the shorter column
                ports[side][int(index)] = label
        ids[node.group(1)] = name
        systems[name] = kind
        inputs[name] = tuple(ports["u"][i] for i in sorted(ports["u"]))
        outputs[name] = tuple(ports["y"][i] for i in sorted(ports["y"]))
    if not systems:
        raise ValueError("no system blocks in the Graphviz text")
    exported = {}
    for node in _IN_NODE.finditer(text):
        exported = {int(i): html.unescape(label).strip()
                    for i, label in _IN_PORT.findall(node.group(0))}
        ids[node.group(1)] = INPUTS_BLOCK
        systems[INPUTS_BLOCK], inputs[INPUTS_BLOCK] = INPUTS_BLOCK, ()
        outputs[INPUTS_BLOCK] = tuple(exported[i] for i in sorted(exported))
    connections = set()
    for line in text.splitlines():
        if "->" not in line:
            continue
        edge = _IN_EDGE.match(line.strip())
        if edge is not None:
            src, out, dst, inp = edge.groups()
            try:
                connections.add((INPUTS_BLOCK, exported[int(out)], ids[dst],
                                 inputs[ids[dst]][int(inp)]))
            except (KeyError, IndexError):
                raise ValueError(f"Graphviz edge {line.strip()!r} names no known port") \
                    from None
            continue
        edge = _EDGE.match(line.strip())
        if edge is None:
            raise ValueError(f"unknown Graphviz edge {line.strip()!r}")
        src, out, dst, inp = edge.groups()
        try:
            connections.add((ids[src], outputs[ids[src]][int(out)],
                             ids[dst], inputs[ids[dst]][int(inp)]))
        except (KeyError, IndexError):
            raise ValueError(f"Graphviz edge {line.strip()!r} names no known port") from None
    return DiagramStructure(systems, inputs, outputs, frozenset(connections))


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


def DefaultDiagram(scenario=None):
    """The default closed-loop diagram (``scenario`` or ``Scenario(name="closed_loop")``)."""
    return MakeQuadrupedDiagram(scenario or Scenario(name="closed_loop")).diagram


def DiagramGraphviz(scenario=None) -> str:
    """Canonical Graphviz text of the default closed-loop diagram (one level deep)."""
    return canonical_graphviz(DefaultDiagram(scenario).GetGraphvizString(max_depth=1))


def WriteDiagramFiles(folder: Path) -> tuple[Path, Path | None]:
    """Write the .dot file and, if Graphviz's ``dot`` is installed, the .svg into folder."""
    folder.mkdir(parents=True, exist_ok=True)
    dot_path = folder / DOT_FILE
    dot_path.write_text(DiagramGraphviz())
    svg_path = None
    if shutil.which("dot"):
        svg_path = folder / SVG_FILE
        subprocess.run(["dot", "-Tsvg", str(dot_path), "-o", str(svg_path)], check=True)
    return dot_path, svg_path
