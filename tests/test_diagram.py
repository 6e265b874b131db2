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


def test_body_contact_monitor_sees_the_body_on_the_ground_not_the_feet():
    from pydrake.math import RigidTransform

    from drake_qmpc.diagram import MakeQuadrupedDiagram
    from drake_qmpc.robot import SetStandingState
    from drake_qmpc.scenario import load_scenario

    qd = MakeQuadrupedDiagram(load_scenario("stand"))
    context = qd.diagram.CreateDefaultContext()
    plant_context = qd.plant.GetMyMutableContextFromRoot(context)
    monitor = qd.diagram.GetSubsystemByName("monitor")
    port = monitor.GetOutputPort("body_contact")
    SetStandingState(qd.plant, plant_context)  # the feet press into the ground
    assert port.Eval(monitor.GetMyContextFromRoot(context))[0] == 0.0
    base = qd.plant.GetBodyByName("base")
    qd.plant.SetFreeBodyPose(plant_context, base, RigidTransform([0.0, 0.0, 0.04]))  # belly down
    assert port.Eval(monitor.GetMyContextFromRoot(context))[0] == 1.0
