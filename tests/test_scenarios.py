"""The scenario files of diagrams/: each loads, matches the paper's settings, and builds."""

import numpy as np
import pytest

from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.scenario import list_scenarios, load_scenario

EXPECTED = {"stand", "trot_in_place", "trot_straight", "stand_attitude", "trot_circle_attitude"}


def test_every_expected_scenario_has_a_file():
    assert EXPECTED <= set(list_scenarios())


@pytest.mark.parametrize("name", sorted(list_scenarios()))
def test_scenario_loads_and_builds(name):
    scenario = load_scenario(name)
    assert scenario.name == name  # the output folder and the file agree
    assert scenario.description.strip() and "\n" not in scenario.description
    if scenario.has_command:  # a command timeline, followed in closed loop
        reference = None
        assert scenario.sim_duration() == pytest.approx(scenario.reference.duration)
    else:
        reference = scenario.make_reference()
        assert reference.name == scenario.reference.name
    assert scenario.sim_duration(reference) > 0
    qd = MakeQuadrupedDiagram(scenario)
    assert qd.duration == pytest.approx(scenario.sim_duration(reference))
    assert {"body_state", "body_reference", "solve_info", "contact_forces"} <= set(qd.loggers)
    # The MPC runs the scenario's settings, with the plant's mass (no payload here).
    assert (qd.mpc.config.variant, qd.mpc.config.horizon, qd.mpc.config.dt) == \
        (scenario.mpc.variant, scenario.mpc.horizon, scenario.mpc.dt)
    assert qd.mpc.config.mass == pytest.approx(
        qd.plant.CalcTotalMass(qd.plant.CreateDefaultContext()))


@pytest.mark.parametrize(
    ("name", "reference", "gait", "horizon"),
    [
        ("stand", "stand", "stand", 10),
        ("trot_in_place", "stand", "trot", 10),  # the standing reference, trotting
        # Sec. IV-A: K = 10 (one 0.5 s gait cycle), except 5 for trotting in straight lines.
        ("trot_straight", "trot_straight", "trot", 5),
        ("stand_attitude", "stand_attitude", "stand", 10),
        ("trot_circle_attitude", "trot_circle_attitude", "trot", 10),
    ],
)
def test_scenario_settings_follow_the_paper(name, reference, gait, horizon):
    scenario = load_scenario(name)
    assert scenario.reference.name == reference
    assert scenario.gait.name == gait
    assert scenario.mpc.horizon == horizon
    assert scenario.mpc.dt == pytest.approx(0.05)
    assert scenario.mpc_period == pytest.approx(0.01)  # 100 Hz
    if gait == "trot":
        # A standing start: the trot begins after the robot has settled.
        assert 0.0 < scenario.gait.start_time <= 1.0


def test_smoke_scenarios_are_short():
    assert load_scenario("stand").sim_duration() == pytest.approx(3.0)
    trot = load_scenario("trot_in_place")
    assert trot.sim_duration() == pytest.approx(4.0)
    assert trot.gait.start_time == pytest.approx(0.5)


def test_trot_straight_uses_the_papers_profile():
    ref = load_scenario("trot_straight").make_reference()
    t = ref.times
    s = ref.eval_many(t)
    assert s.p_WC[:, 0].max() == pytest.approx(2.0, abs=1e-6)  # 2 m forward, then back
    assert np.abs(s.v_WC[:, 0]).max() == pytest.approx(0.5, abs=1e-6)  # 0.5 m/s cruise
    assert np.abs(s.rpy_dot[:, 2]).max() == pytest.approx(0.6, abs=1e-6)  # 0.6 rad/s turns
    assert s.rpy[:, 2].min() == pytest.approx(-np.pi, abs=1e-6)  # turned around
