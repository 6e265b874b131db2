"""The diagram's wiring and its committed Graphviz rendering."""

from pathlib import Path

import numpy as np
import pytest

from drake_qmpc.graphviz import (
    DOT_FILE,
    DRAWINGS_DIR,
    DefaultDiagram,
    DiagramGraphviz,
    diagram_structure,
    parse_graphviz,
)

ROOT = Path(__file__).resolve().parent.parent
COMMITTED = ROOT / DRAWINGS_DIR / DOT_FILE


@pytest.fixture(scope="module")
def diagram():
    return DefaultDiagram()


def test_committed_block_diagram_is_current(diagram):
    # The structure, not the text: Drake releases differ in the ports of their own systems
    # (1.58's plant has surface_speeds/surface_displacements) and in how they write them, so
    # the unconnected ports of Drake's systems are left out on both sides.
    live = diagram_structure(diagram)
    committed = parse_graphviz(COMMITTED.read_text())
    drake = live.drake_systems()
    diff = committed.without_unconnected_ports(drake).differences(
        live.without_unconnected_ports(drake))
    assert not diff, (f"{DRAWINGS_DIR / DOT_FILE} (first) is stale against the diagram "
                      "(second): run scripts/render_diagram.py\n" + "\n".join(diff))


def test_graphviz_reader_agrees_with_the_diagram_api(diagram):
    # Guards the reader the committed check relies on, on the Drake version installed.
    live = diagram_structure(diagram)
    rendered = parse_graphviz(DiagramGraphviz())
    assert rendered.differences(live) == []
    assert rendered == live
    assert len(live.connections) > 10


def test_structure_comparison_sees_a_changed_port_or_wire():
    text = COMMITTED.read_text()
    base = parse_graphviz(text)
    renamed = parse_graphviz(text.replace(">solve_info<", ">solver_info<"))
    assert any("'mpc': output ports" in d and "solver_info" in d
               for d in base.differences(renamed))
    edges = [line for line in text.splitlines() if "->" in line]
    rewired = parse_graphviz(text.replace(edges[0] + "\n", ""))
    assert len(base.differences(rewired)) == 1
    assert "only in the first" in base.differences(rewired)[0]
    with pytest.raises(ValueError, match="unknown Graphviz edge"):
        parse_graphviz(text.replace(edges[0], edges[0].replace(":w", "")))
    with pytest.raises(ValueError, match="no known port"):
        parse_graphviz(text.replace(edges[0], edges[0].replace(":u", ":u99")))


def test_diagram_has_the_papers_blocks_and_named_ports(diagram):
    s = diagram_structure(diagram)
    for name in ("estimator", "reference", "mpc", "torque", "plant"):
        assert name in s.systems
    assert "solve_info" in s.outputs["mpc"]
    assert "joint_torques" in s.outputs["torque"]
    for wire in (("plant", "state", "estimator", "plant_state"),
                 ("estimator", "estimated_state", "mpc", "estimated_state"),
                 ("estimator", "foot_positions", "reference", "foot_positions"),
                 ("reference", "mpc_command", "mpc", "mpc_command"),
                 ("reference", "leg_reference", "torque", "leg_reference"),
                 ("mpc", "contact_forces", "torque", "contact_forces")):
        assert wire in s.connections, wire


def test_body_contact_monitor_sees_the_body_on_the_ground_not_the_feet():
    from pydrake.math import RigidTransform

    from drake_qmpc.diagram import MakeQuadrupedDiagram
    from drake_qmpc.robots.loading import SetStandingState
    from drake_qmpc.scenario import load_scenario

    qd = MakeQuadrupedDiagram(load_scenario("stand"))
    context = qd.diagram.CreateDefaultContext()
    plant_context = qd.plant.GetMyMutableContextFromRoot(context)
    monitor = qd.diagram.GetSubsystemByName("monitor")
    port = monitor.GetOutputPort("body_contact")
    SetStandingState(qd.plant, plant_context, qd.model)  # the feet press into the ground
    assert port.Eval(monitor.GetMyContextFromRoot(context))[0] == 0.0
    base = qd.plant.GetBodyByName("base")
    qd.plant.SetFreeBodyPose(plant_context, base, RigidTransform([0.0, 0.0, 0.04]))  # belly down
    assert port.Eval(monitor.GetMyContextFromRoot(context))[0] == 1.0


def test_measured_foot_forces_carry_the_weight_standing():
    # The FootForces system reads the plant's contact results: standing still, the ground
    # carries the robot's weight on its four feet, each foot about a quarter of it.
    import dataclasses

    from drake_qmpc.diagram import MakeQuadrupedDiagram, SimulateQuadruped
    from drake_qmpc.scenario import Scenario

    qd = MakeQuadrupedDiagram(dataclasses.replace(Scenario(), duration=0.6))
    result = SimulateQuadruped(qd)
    log = result.logs["foot_forces"]
    late = log["t"] >= 0.3
    f = log["x"][late].reshape(-1, 4, 3)
    weight = qd.model.mass * 9.81
    assert abs(f[:, :, 2].sum(axis=1).mean() - weight) < 0.03 * weight
    assert np.all(f[:, :, 2].mean(axis=0) > 0.15 * weight)
    assert np.abs(f[:, :, :2]).max() < 0.05 * weight  # no sideways push standing
