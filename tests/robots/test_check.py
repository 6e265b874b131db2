"""The robot checks (``qmpc robot check``): table1 is clean, and robots made wrong on purpose
(a modified copy of models/table1.yaml and models/quadruped.urdf) are caught, naming the
robot YAML field."""

import logging

import numpy as np
import pytest

from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.check import ERROR, OK, WARNING, CheckRobot
from drake_qmpc.robots.stance_picture import WriteStancePicture
from tests.conftest import requires_robots_extra
from tests.table1 import MODELS, Table1Copy


def levels(check, level: str) -> dict[str, str]:
    """Field -> message of the findings at ``level`` (one per field, the last)."""
    return {f.field: f.message for f in check.findings if f.level == level}


def test_table1_is_clean():
    check = CheckRobot(MODELS / "table1.yaml")
    assert check.errors == [] and check.warnings == []
    ok = levels(check, OK)
    assert {"legs.*.knee", "stance.hip_to_foot", "urdf", "actuators.effort_limits",
            "legs.*.foot_frame", "defaults"} <= set(ok)
    assert "64% of the legs' reach 0.440 m" in ok["stance.hip_to_foot"]
    assert "6.1x margin" in ok["actuators.effort_limits"]
    table = dict(check.table)
    assert table["mass"] == "13.16 kg" and table["stance height"].startswith("0.300 m")
    assert table["thigh, shank"] == "0.220, 0.220 m"
    # The stance's points: ab/ad, hip, knee and foot of each leg, the foot 0.28 m below.
    assert [name for name, _ in check.legs["FL"]] == [
        "FL_hip_abad", "FL_hip_pitch", "FL_knee", "FL_foot_center"]
    np.testing.assert_allclose(check.legs["RR"][-1][1], [-0.19, -0.15, -0.28], atol=1e-9)
    assert len(check.base_boxes) == 1


@pytest.mark.parametrize("depth, level, words", [
    ("0.75", ERROR, ("FL FR RL RR: the foot 0.750 m from the hip is beyond the leg's reach "
                     "0.440 m (thigh 0.220 + shank 0.220 m)")),
    ("0.43", ERROR, "needs a straighter knee than its limits allow (at most 0.426 m)"),
    ("0.42", WARNING, "nearly straight: 0.420 m is 95% of its reach"),
    ("0.05", ERROR, "needs the knee bent beyond its limits"),
])
def test_an_unreachable_or_straight_stance_is_found(tmp_path, depth, level, words):
    robot = Table1Copy(tmp_path, yaml=[("stance: {hip_to_foot: 0.28}",
                                        f"stance: {{hip_to_foot: {depth}}}")])
    check = CheckRobot(robot)
    assert words in levels(check, level)["stance.hip_to_foot"]
    assert [f.level for f in check.findings if f.field == "stance.hip_to_foot"] == [level]
    assert bool(check.errors) == (level == ERROR)


def test_stance_joint_angles_outside_the_limits_are_found(tmp_path):
    angles = "\n".join(f"    {leg}: [0.0, 0.9, {-3.0 if leg == 'RL' else -1.8}]"
                       for leg in ("FL", "FR", "RL", "RR"))
    robot = Table1Copy(tmp_path, yaml=[("stance: {hip_to_foot: 0.28}",
                                        f"stance:\n  joint_angles:\n{angles}")])
    errors = levels(CheckRobot(robot), ERROR)
    assert errors == {"stance.joint_angles.RL": (
        "RL's knee angle -3.000 rad is outside the limits [-2.700, -0.500] rad of 'RL_knee'")}


def test_a_knee_direction_against_its_limits_is_found(tmp_path):
    robot = Table1Copy(tmp_path, yaml=[("foot_frame: FR_calf,",
                                        "knee: forward, foot_frame: FR_calf,")])
    errors = levels(CheckRobot(robot), ERROR)
    assert list(errors) == ["legs.FR.knee"]
    assert errors["legs.FR.knee"].startswith(
        "forward, but the limits [-2.700, -0.500] rad of 'FR_knee' bend the knee backward "
        "only (set legs.FR.knee: backward)")


def test_knee_limits_that_forbid_the_backward_knee_are_found(tmp_path):
    robot = Table1Copy(tmp_path, urdf=[('lower="-2.7" upper="-0.5"', 'lower="0.5" upper="2.7"')])
    errors = levels(CheckRobot(robot), ERROR)
    assert sorted(errors) == ["legs.FL.knee", "legs.FR.knee", "legs.RL.knee", "legs.RR.knee"]
    assert "backward, but the limits [0.500, 2.700] rad of 'RL_knee' bend the knee forward " \
           "only (set legs.RL.knee: forward)" in errors["legs.RL.knee"]


def test_effort_too_weak_to_stand_is_found(tmp_path):
    robot = Table1Copy(tmp_path, urdf=[('effort="33.5"', 'effort="3.0"')])
    check = CheckRobot(robot)
    message = levels(check, ERROR)["actuators.effort_limits"]
    assert message.startswith("too weak to stand: the most loaded joint, RL's knee 'RL_knee', "
                              "needs 5.53 of 3.00 N m")
    # Within the limits but with less than 1.5x to spare: a warning with the ratio.
    weak = "replace_collision: false\nactuators: {effort_limits: [8.0, 8.0, 8.0]}"
    robot = Table1Copy(tmp_path, yaml=[("replace_collision: false", weak)])
    check = CheckRobot(robot)
    assert check.errors == []
    assert [f.message for f in check.warnings] == [
        ("standing leaves a margin of 1.45x only (under 1.5x): the most loaded joint, RL's "
         "knee 'RL_knee', needs 5.53 of 8.00 N m"),
        ("it can stand but not trot: on two diagonal feet FL's knee 'FL_knee' needs 10.91 of "
         "8.00 N m (0.73x)")]


def test_an_unphysical_inertia_is_found(tmp_path):
    robot = Table1Copy(tmp_path, urdf=[('ixx="0.067" ixy="0" ixz="0" iyy="0.272"',
                                        'ixx="0.01" ixy="0" ixz="0" iyy="0.01"')])
    message = levels(CheckRobot(robot), ERROR)["urdf"]
    assert "link 'base' (12.4 kg): its inertia breaks the triangle inequality" in message


def test_a_base_box_below_the_ground_and_off_the_urdf_is_found(tmp_path):
    tall = "replace_collision: true\nbase_box: [0.42, 0.22, 0.70]"
    robot = Table1Copy(tmp_path, yaml=[("replace_collision: false", tall)])
    check = CheckRobot(robot)
    assert "reaches 0.050 m below the ground at the stance" in levels(check, ERROR)["base_box"]
    assert "the URDF's box of 'base' spans (+0.420, +0.220, +0.100) m" in \
        levels(check, WARNING)["base_box"]


def test_a_foot_sphere_off_the_urdfs_is_found(tmp_path):
    robot = Table1Copy(tmp_path, yaml=[("foot_frame: RL_calf, foot_offset: [0, 0, -0.22]",
                                        "foot_frame: RL_calf, foot_offset: [0, 0, -0.21]")])
    message = levels(CheckRobot(robot), WARNING)["legs.RL.foot_offset"]
    assert "the URDF's collision sphere of 'RL_calf' is at (+0.000, +0.000, -0.220) m" in message
    assert "(10 mm off)" in message


def test_raise_errors_names_the_fields_and_logs_each_warning_once(tmp_path, caplog):
    robot = Table1Copy(tmp_path, yaml=[("stance: {hip_to_foot: 0.28}",
                                        "stance: {hip_to_foot: 0.42}")])
    with caplog.at_level(logging.WARNING, logger="drake_qmpc"):
        CheckRobot(robot).raise_errors()
    assert [r.getMessage() for r in caplog.records] == [
        ("mine.yaml: robot check: stance.hip_to_foot: FL FR RL RR: the leg nearly straight: "
         "0.420 m is 95% of its reach 0.440 m (the knee near its singularity cannot push the "
         "base up)"),
        ("mine.yaml: robot check: defaults.references.all.base_height: 0.300 m, but the "
         "stance puts the base at 0.440 m: the references hold it 0.140 m lower")]
    robot = Table1Copy(tmp_path, yaml=[("stance: {hip_to_foot: 0.28}",
                                        "stance: {hip_to_foot: 0.75}")])
    with pytest.raises(ConfigError, match=r"mine.yaml: robot check: stance.hip_to_foot: FL FR "
                       r"RL RR: the foot 0.750 m .*beyond the leg's reach.*see qmpc robot check"):
        CheckRobot(robot).raise_errors()


def test_the_defaults_a_run_gets_and_their_base_height(tmp_path):
    rows = {what: (value, source) for what, value, source in
            CheckRobot(MODELS / "table1.yaml").defaults}
    assert rows["references.all.base_height"] == ("0.3", "robot YAML")
    assert rows["command_limits.height_max"] == ("0.34", "derived")
    assert rows["mpc.f_max"] == ("160", "robot YAML (derived: 150)")
    # A robot YAML whose references stand lower than its stance: a warning naming the field.
    robot = Table1Copy(tmp_path, yaml=[("all: {base_height: 0.30}", "all: {base_height: 0.25}")])
    assert levels(CheckRobot(robot), WARNING) == {"defaults.references.all.base_height": (
        "0.250 m, but the stance puts the base at 0.300 m: the references hold it 0.050 m "
        "lower")}


def test_the_picture_is_a_png(tmp_path):
    path = WriteStancePicture(CheckRobot(MODELS / "table1.yaml"), tmp_path / "a" / "s.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20_000


@requires_robots_extra
@pytest.mark.parametrize("path", sorted(MODELS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_robot_passes(path):
    check = CheckRobot(path)
    assert check.errors == [], [str(f) for f in check.errors]


def test_the_robot_that_is_not_shipped(make_robot):
    """scripts/make_robot.py's robot (an X of knees, hips below the body): clean, and wrong
    in the ways its options make it."""
    check = CheckRobot(make_robot())
    assert check.errors == [] and check.warnings == []
    assert "FL backward, FR backward, RL forward, RR forward" in levels(check, OK)["legs.*.knee"]
    errors = levels(CheckRobot(make_robot("--wrong-knee-limits", name="knees")), ERROR)
    assert sorted(errors) == ["legs.FL.knee", "legs.FR.knee", "legs.RL.knee", "legs.RR.knee"]
    assert "(set legs.RL.knee: backward)" in errors["legs.RL.knee"]
    errors = levels(CheckRobot(make_robot("--effort", "10", name="weak")), ERROR)
    assert errors["actuators.effort_limits"].startswith("too weak to stand")
