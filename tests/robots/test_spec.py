"""Robot YAMLs: loading, errors naming the field, and the scenario's load order
(code defaults -> the robot's defaults -> the scenario file)."""

import pytest

from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.spec import list_robots, load_robot_spec
from drake_qmpc.scenario import Scenario, check_robot_defaults, load_scenario


def test_table1_is_known_and_its_defaults_are_the_code_defaults():
    assert "table1" in list_robots()
    spec = load_robot_spec("table1")
    assert spec.name == "table1" and not spec.replace_collision
    for name in ("trot_in_place", "stand"):
        sc = load_scenario(name)
        code = Scenario()
        assert sc.robot == "table1"
        assert sc.mpc.f_max == code.mpc.f_max and sc.torque == code.torque
        assert sc.reference.base_height == 0.30


def test_unknown_robot_lists_the_known_ones():
    with pytest.raises(ConfigError, match="unknown robot 'nope'; known: .*table1"):
        load_robot_spec("nope")
    with pytest.raises(ConfigError, match="unknown robot"):
        load_scenario("stand", robot="nope")


def _robot_yaml(tmp_path, text: str):
    base = (list_robots()["table1"]).read_text()
    path = tmp_path / "mine.yaml"
    path.write_text(base.replace("urdf: quadruped.urdf",
                                 f"urdf: {list_robots()['table1'].parent / 'quadruped.urdf'}")
                    + text)
    return path


def test_robot_defaults_apply_under_the_scenario_file(tmp_path):
    robot = _robot_yaml(tmp_path, "")
    text = robot.read_text().replace("f_max: 160.0", "f_max: 99.0").replace(
        "all: {base_height: 0.30}", "all: {base_height: 0.31}")
    robot.write_text(text)
    sc = load_scenario("trot_in_place", robot=str(robot))
    assert sc.mpc.f_max == 99.0 and sc.reference.base_height == 0.31
    assert sc.mpc.horizon == 10 and sc.gait.name == "trot"  # the scenario file's
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"robot: {robot}\nmpc: {{f_max: 77.0}}\n"
                        "reference: !StandParams {base_height: 0.29}\n")
    sc = load_scenario(scenario)
    assert sc.mpc.f_max == 77.0 and sc.reference.base_height == 0.29


@pytest.mark.parametrize("edit, message", [
    ("defaults:\n  mpc: {horizon: ten}\n", "defaults.mpc.horizon: expected an integer"),
    ("defaults:\n  references: {trot: {speed: 1.0}}\n", "defaults.references.trot: unknown"),
    ("defaults:\n  references: {stand: {speed: 1.0}}\n",
     "defaults.references.stand.speed: unknown key"),
    ("knees: 3\n", "knees: unknown key"),
])
def test_bad_robot_yaml_names_the_field(tmp_path, edit, message):
    path = _robot_yaml(tmp_path, "")
    text = path.read_text()
    text = text[:text.index("\ndefaults:") + 1] + edit if edit.startswith("defaults") else text + edit
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        # The robot file's own fields are checked as it loads, its defaults (a partial
        # scenario) by the scenario's schema.
        check_robot_defaults(load_robot_spec(path))


def test_a_missing_imu_frame_names_the_field(tmp_path):
    from drake_qmpc.diagram import MakeQuadrupedDiagram
    from drake_qmpc.scenario import Scenario

    path = _robot_yaml(tmp_path, "imu_frame: no_such_link\n")
    with pytest.raises(ConfigError, match="imu_frame: no frame 'no_such_link'"):
        MakeQuadrupedDiagram(Scenario(robot=str(path), duration=1.0))


def _robot_folder(folder, name: str, description: str):
    """A copy of table1 (its YAML and URDF) named ``name`` in ``folder``."""
    folder.mkdir(exist_ok=True)
    shipped = list_robots()["table1"]
    (folder / "quadruped.urdf").write_bytes((shipped.parent / "quadruped.urdf").read_bytes())
    text = shipped.read_text().replace("name: table1", f"name: {name}")
    text = text.replace(text[text.index("description:"):text.index("\nurdf:")],
                        f'description: "{description}"')
    (folder / f"{name}.yaml").write_text(text)
    return folder / f"{name}.yaml"


def test_the_robot_path_adds_folders_before_the_shipped_robots(tmp_path, monkeypatch):
    import os

    from drake_qmpc.robots.spec import find_robots, models_dir, robot_path

    first, second = tmp_path / "first", tmp_path / "second"
    mine = _robot_folder(first, "mine", "Mine.")
    own_table1 = _robot_folder(first, "table1", "My table1.")
    _robot_folder(second, "mine", "Another mine.")
    monkeypatch.setenv("DRAKE_QMPC_ROBOT_PATH",
                       os.pathsep.join([str(first), "", str(tmp_path / "missing"), str(second)]))
    assert robot_path() == [first, tmp_path / "missing", second, models_dir()]
    robots = list_robots()
    assert robots["mine"] == mine and robots["table1"] == own_table1  # the first folder wins
    assert "go1" in robots  # the shipped ones are still there
    assert find_robots()["table1"] == [own_table1, models_dir() / "table1.yaml"]
    assert load_robot_spec("mine").description == "Mine."
    assert load_scenario("stand", robot="mine").robot == "mine"
    monkeypatch.delenv("DRAKE_QMPC_ROBOT_PATH")
    assert "mine" not in list_robots() and list_robots()["table1"].parent == models_dir()


def test_the_same_joint_on_two_legs_names_the_leg(tmp_path):
    path = _robot_yaml(tmp_path, "")
    text = path.read_text()
    path.write_text(text.replace("FR: {joints: [FR_hip_abad, FR_hip_pitch, FR_knee]",
                                 "FR: {joints: [FL_hip_abad, FR_hip_pitch, FR_knee]"))
    with pytest.raises(ConfigError, match=r": legs.FR.joints: joint 'FL_hip_abad' is named by "
                                          r"legs.FL too$"):
        load_robot_spec(path)
    path.write_text(text.replace("FR: {joints: [FR_hip_abad, FR_hip_pitch, FR_knee]",
                                 "FR: {joints: [FR_hip_abad, FR_hip_pitch, FR_hip_pitch]"))
    with pytest.raises(ConfigError, match="legs.FR.joints: joint 'FR_hip_pitch' is named twice"):
        load_robot_spec(path)
