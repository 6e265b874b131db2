"""The diagram's wiring and its committed Graphviz rendering."""

from pathlib import Path

from drake_qmpc.graphviz import DOT_FILE, DiagramGraphviz

ROOT = Path(__file__).resolve().parent.parent


def test_committed_block_diagram_is_current():
    committed = (ROOT / "diagrams" / DOT_FILE).read_text()
    assert committed == DiagramGraphviz(), (
        "diagrams/quadruped_diagram.dot is stale: run scripts/render_diagram.py")


def test_diagram_has_the_papers_blocks_and_named_ports():
    text = DiagramGraphviz()
    for name in ("estimator", "reference", "mpc", "torque", "plant"):
        assert f"name={name}" in text
    for port in ("estimated_state", "foot_positions", "mpc_command", "leg_reference",
                 "contact_forces", "joint_torques", "solve_info"):
        assert port in text
