"""drake_qmpc.yaml_schema's file reading: a key given twice at any depth, and bytes that are
not UTF-8, each one line naming the file and the field (checking against a schema is
tested through the scenario: tests/test_scenario_schema.py)."""

import pytest

from drake_qmpc.errors import ConfigError
from drake_qmpc.yaml_schema import duplicate_key, read_mapping_file, read_text_file


@pytest.mark.parametrize("text, expected", [
    ("a: 1\nb: 2\na: 3\n", "a: duplicate key (lines 1 and 3)"),
    ("mpc:\n  horizon: 5\n  dt: 0.05\n  horizon: 6\n", "mpc.horizon: duplicate key (lines 2 and 4)"),
    ("pushes:\n  - {start: 1.0}\n  - {start: 1.0, start: 2.0}\n",
     "pushes[1].start: duplicate key (lines 3 and 3)"),
    ("reference: !TrotStraightParams\n  cruise_speed: 0.4\n  cruise_speed: 0.5\n",
     "reference.cruise_speed: duplicate key (lines 2 and 3)"),
    ("a: {b: {c: 1}}\na2: 1\nz: {y: 1, y: 2}\n", "z.y: duplicate key (lines 3 and 3)"),
])
def test_a_key_given_twice_is_named_with_its_lines(text, expected):
    assert duplicate_key(text) == expected


def test_merge_keys_and_anchors_are_not_duplicates():
    assert duplicate_key("base: &b {w: 1, v: 2}\nmine:\n  <<: *b\n  w: 3\nagain: *b\n") is None
    assert duplicate_key("a: [\n") is None  # invalid YAML: the loader reports it


def test_a_file_with_a_duplicate_key_is_refused(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("name: x\nmpc:\n  horizon: 5\n  horizon: 6\n")
    with pytest.raises(ConfigError) as info:
        read_mapping_file(path, "scenario file", "scenario")
    assert str(info.value) == f"{path}: mpc.horizon: duplicate key (lines 3 and 4)"


@pytest.mark.parametrize("data, expected", [
    (b'name: x\ndescription: "caf\xe9"\n', "description: not UTF-8 text (line 2, byte {byte}: b'\\xe9')"),
    (b"name: x\npushes:\n  - {start: 1.0}\n  - {force: [1, 2, \xff]}\n",
     "pushes[1].force[2]: not UTF-8 text (line 4, byte {byte}: b'\\xff')"),
    ('description: "\u00e9\u00e9"\nname: "x'.encode() + b'\xe9"\n',
     "name: not UTF-8 text (line 2, byte {byte}: b'\\xe9')"),
    (b"name: x\nmpc:\n  horizon: 4  # caf\xe9\n  dt: 0.05\n",  # in a comment: no field
     "not UTF-8 text (line 3, byte {byte}: b'\\xe9')"),
])
def test_bytes_that_are_not_utf8_are_named_by_field_and_line(tmp_path, data, expected):
    path = tmp_path / "s.yaml"
    path.write_bytes(data)
    with pytest.raises(ConfigError) as info:
        read_mapping_file(path, "scenario file", "scenario")
    byte = max(data.rfind(b"\xe9"), data.rfind(b"\xff"))  # the one bad byte's offset
    assert str(info.value) == f"{path}: {expected.format(byte=byte)}"


def test_a_text_file_that_is_not_utf8_is_named_by_line(tmp_path):
    path = tmp_path / "robot.urdf"
    path.write_bytes(b"<robot>\n<!-- caf\xe9 -->\n</robot>\n")
    with pytest.raises(ConfigError) as info:
        read_text_file(path)
    assert str(info.value) == f"{path}: not UTF-8 text (line 2, byte 16: b'\\xe9')"
    path.write_text("<robot>caf\u00e9</robot>")
    assert read_text_file(path) == "<robot>caf\u00e9</robot>"
