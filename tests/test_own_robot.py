"""A robot that is not shipped, given by path with a minimal YAML (no ``defaults``): its
scenario values come from its own size, it stands at its own height and trots."""

import dataclasses

import numpy as np
import pytest

from drake_qmpc.core.layout import STATE
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.loading import LoadQuadrupedModel
from drake_qmpc.robots.spec import load_robot_spec
from drake_qmpc.robots.urdf import WithUrdfGeometry
from drake_qmpc.scenario import load_scenario
from drake_qmpc.simulate import SimulateQuadruped

STANCE_HEIGHT = 0.505  # scripts/make_robot.py's default


def test_a_minimal_robot_gets_its_own_height_and_limits(make_robot):
    path = make_robot()
    sc = load_scenario("gait_trot", robot=str(path))
    assert sc.reference.base_height == pytest.approx(STANCE_HEIGHT)
    lim = sc.command_limits
    assert lim.height_min < STANCE_HEIGHT < lim.height_max
    assert lim.height_max > 0.34 + 0.1  # not the paper's robot's 0.34 m
    assert sc.mpc.f_max == pytest.approx(1.2 * 24.04 * 9.81, rel=0.02)  # by its weight
    assert sc.mpc.inertia_source == "composite"
    assert sc.torque.gravity_compensation  # 1 kg legs: 17 % of the mass
    stand = load_scenario("stand", robot=str(path))
    assert stand.reference.base_height == pytest.approx(STANCE_HEIGHT)


def test_the_urdf_gives_the_foot_radius_and_the_base_box(make_robot):
    path = make_robot("--foot-radius", "0.03")
    spec = WithUrdfGeometry(load_robot_spec(path))
    assert spec.foot_radius == 0.03
    assert spec.base_box == [0.75, 0.3, 0.12] and spec.base_box_center == [0.0, 0.0, 0.0]
    model = LoadQuadrupedModel(load_robot_spec(path))
    assert model.foot_radius == 0.03
    assert model.nominal_base_height == pytest.approx(STANCE_HEIGHT)  # the feet reach down


def test_a_urdf_without_foot_spheres_needs_foot_radius(make_robot):
    path = make_robot()
    urdf = path.with_suffix(".urdf")
    urdf.write_text(urdf.read_text().replace('<collision><geometry><sphere radius="0.025"/>'
                                             '</geometry></collision>', ""))
    with pytest.raises(ConfigError, match=r"longleg\.yaml: foot_radius: give the feet's"):
        LoadQuadrupedModel(load_robot_spec(path))
    path.write_text(path.read_text() + "foot_radius: 0.025\n")
    assert LoadQuadrupedModel(load_robot_spec(path)).foot_radius == 0.025


def test_the_robot_yaml_then_the_scenario_override_what_is_derived(make_robot, tmp_path):
    path = make_robot()
    path.write_text(path.read_text() + "defaults:\n  command_limits: {height_max: 0.53}\n"
                    "  references:\n    all: {base_height: 0.5}\n")
    sc = load_scenario("gait_walk", robot=str(path))
    assert sc.command_limits.height_max == 0.53 and sc.reference.base_height == 0.5
    assert sc.command_limits.height_min < 0.5  # the rest still derived
    weights = tmp_path / "w.yaml"
    weights.write_text("command_limits: {height_max: 0.52}\n")
    sc = load_scenario("gait_walk", robot=str(path), overlays=[weights])
    assert sc.command_limits.height_max == 0.52


def test_a_minimal_robot_stands_at_its_height_and_trots_in_place(make_robot):
    path = make_robot()
    for name, duration, tolerance in (("stand", 1.0, 0.01), ("trot_in_place", 2.5, 0.03)):
        sc = load_scenario(name, robot=str(path))
        sc = dataclasses.replace(sc, duration=duration).with_controller("proposed")
        res = SimulateQuadruped(MakeQuadrupedDiagram(sc))
        assert not res.fell, name
        z = res.logs["plant_state"]["x"][:, STATE.p][:, 2]
        assert np.max(np.abs(z - STANCE_HEIGHT)) <= tolerance, name
