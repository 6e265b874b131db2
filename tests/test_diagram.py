"""The diagram's wiring and its committed Graphviz rendering."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from drake_qmpc.core.estimation import ESTIMATOR_KINDS
from drake_qmpc.core.gait import GAIT_NAMES, GaitConfig
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.diagram.control import MakeCommandMode
from drake_qmpc.diagram.estimation import ESTIMATOR_FACTORIES, MakeEstimator
from drake_qmpc.errors import ConfigError
from drake_qmpc.graphviz import (
    DOT_FILE,
    DRAWINGS_DIR,
    DefaultDiagram,
    DiagramGraphviz,
    diagram_structure,
    parse_graphviz,
)
from drake_qmpc.robots.loading import SetStandingState
from drake_qmpc.scenario import Scenario, load_scenario
from drake_qmpc.simulate import SimulateQuadruped
from drake_qmpc.systems.command_reference import CommandReference
from drake_qmpc.systems.kinematic_inertial import KinematicInertialEstimator
from drake_qmpc.systems.mocap_imu import MocapImuEstimator
from drake_qmpc.systems.offline_reference import OfflineReference
from drake_qmpc.systems.truth import TruthEstimator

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
    qd = MakeQuadrupedDiagram(dataclasses.replace(Scenario(), duration=0.6))
    result = SimulateQuadruped(qd)
    log = result.logs["foot_forces"]
    late = log["t"] >= 0.3
    f = log["x"][late].reshape(-1, 4, 3)
    weight = qd.model.mass * 9.81
    assert abs(f[:, :, 2].sum(axis=1).mean() - weight) < 0.03 * weight
    assert np.all(f[:, :, 2].mean(axis=0) > 0.15 * weight)
    assert np.abs(f[:, :, :2]).max() < 0.05 * weight  # no sideways push standing


def _scenario(yaml: str = "", **fields) -> Scenario:
    sc = yaml_load_typed(schema=Scenario, data=yaml or "{}", defaults=Scenario(duration=1.0))
    return dataclasses.replace(sc, **fields)


@pytest.mark.parametrize(("kind", "cls"), list(zip(ESTIMATOR_KINDS, (
    TruthEstimator, MocapImuEstimator, KinematicInertialEstimator), strict=True)))
def test_the_estimator_of_each_kind(kind, cls):
    qd = MakeQuadrupedDiagram(_scenario(f"estimator: {{kind: {kind}}}"))
    assert type(qd.estimator) is cls
    assert (qd.sensors is None) == (kind == "truth")
    with pytest.raises(ConfigError, match="unknown estimator 'oracle'"):
        MakeEstimator("oracle", qd.model, qd.scenario, qd.plant)


def test_an_estimator_input_the_diagram_lacks_is_a_config_error(monkeypatch):
    class Oracle(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorInputPort("oracle", 3)

    monkeypatch.setitem(ESTIMATOR_FACTORIES, "truth",
                        lambda model, scenario, plant: Oracle())
    with pytest.raises(ConfigError, match="input 'oracle' is none of the diagram's signals"):
        MakeQuadrupedDiagram(_scenario())


def test_the_reference_follows_an_offline_reference_a_timeline_or_the_inputs():
    offline = MakeQuadrupedDiagram(_scenario())
    assert type(offline.reference) is OfflineReference
    # command and gait (exported, not read), e_stop and mode_request (the modes').
    inputs = ["command", "gait", "e_stop", "mode_request"]
    assert [offline.diagram.get_input_port(i).get_name()
            for i in range(offline.diagram.num_input_ports())] == inputs
    driven = MakeQuadrupedDiagram(_scenario(), command_input=True)
    assert type(driven.reference) is CommandReference
    assert driven.diagram.num_input_ports() == 4
    timeline = MakeQuadrupedDiagram(load_scenario("gait_trot"))
    assert type(timeline.reference) is CommandReference
    assert timeline.diagram.num_input_ports() == 2  # the modes' only
    assert timeline.diagram.HasSubsystemNamed("command_timeline")


#: The loggers, in the order of drake_qmpc.diagram._LOGS (no push_wrench without pushes).
LOGGERS = ["log_plant_state", "log_body_state", "log_contact_estimate", "log_body_reference",
           "log_contact_forces", "log_solve_info", "log_joint_torques", "log_torque_info",
           "log_leg_reference", "log_body_contact", "log_mode"]


@pytest.mark.parametrize(("yaml", "systems"), [
    ("", []),
    (("latency: {sensing: 0.003, actuation: 0.002}\n"
      "pushes: [{start: 0.5, force: [20, 0, 0]}]\n"
      "faults: {nan_state: [{start: 0.5, end: 0.51}]}"),
     ["actuation_delay", "sensing_delay", "pushes", "state_faults"]),
    ("estimator: {kind: mocap_imu}\nlatency: {sensing: 0.003}", ["sensors"]),
])
def test_the_steps_add_the_systems_in_their_order(yaml, systems):
    # Drake's order of a diagram's systems is the order they were added in: the steps of
    # MakeQuadrupedDiagram keep it (and the logs with it).
    qd = MakeQuadrupedDiagram(_scenario(yaml))
    loggers = LOGGERS + (["log_push_wrench"] if "pushes" in systems else []) + [
        "log_foot_forces"]
    assert [s.get_name() for s in qd.diagram.GetSystems()] == [
        "plant", "scene_graph", "estimator", "reference", "mpc", "torque", "modes",
        "monitor", "foot_forces", *systems, *loggers]


def test_the_command_modes_swing_heights_are_the_robots():
    sc = load_scenario("gait_trot")
    table = {g.name: g.resolved().swing_height for g in MakeCommandMode(sc).gaits}
    assert table["trot"] == 0.08 and table["pace"] == 0.06  # the paper's robot: the table's
    tall = dataclasses.replace(sc, gait=GaitConfig(name="stand", swing_height=0.15).resolved())
    gaits = {g.name: g.resolved() for g in MakeCommandMode(tall).gaits}
    assert gaits["trot"].swing_height == pytest.approx(0.15)
    assert gaits["pace"].swing_height == pytest.approx(0.06 * 0.15 / 0.08)
    assert gaits["stand"].swing_height == 0.0 and len(gaits) == len(GAIT_NAMES)
    given = dataclasses.replace(tall, reference=dataclasses.replace(
        sc.reference, gaits=[GaitConfig(name="walk", swing_height=0.05)]))
    walk = next(g for g in MakeCommandMode(given).gaits if g.name == "walk")
    assert walk.swing_height == 0.05  # a timeline's own row keeps its value
