"""Terrain built into the plant: its boxes are the plant's geometry, the ground stays under
them, a robot stands on rough ground of hundreds of tiles, and a run on stairs draws the
terrain under its path."""

import json

from drake_qmpc.cli import main
from drake_qmpc.core.terrain import Rough, Slope, Stairs
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.robots.environment import Terrain
from drake_qmpc.scenario import Scenario


def test_the_terrains_boxes_are_the_plants_geometry():
    terrain = Terrain(slopes=[Slope(start=1.0)], stairs=[Stairs(start=6.0)],
                      rough=[Rough(area=[12.0, 13.0, -0.5, 0.5])])
    qd = MakeQuadrupedDiagram(Scenario(duration=0.1, terrain=terrain), log_measured_forces=False)
    inspector = qd.scene_graph.model_inspector()
    names = {inspector.GetName(g).split("::")[-1] for g in inspector.GetAllGeometryIds()}
    boxes = {b.name for b in terrain.layout().boxes}
    assert len(boxes) > 30 and boxes <= names and "ground" in names
    assert Terrain().is_flat and not terrain.is_flat


def test_the_robot_stands_on_rough_ground_of_hundreds_of_tiles(tmp_path):
    # Tens of anchored boxes beside Drake's half space crash its broadphase
    # (RobotLocomotion/drake#19263); the ground is a box on uneven terrain.
    (tmp_path / "rough.yaml").write_text(
        "terrain: {rough: [{amplitude: 0.01, tile: 0.2, area: [-0.6, 4.4, -1.0, 1.0]}]}\n")
    out = tmp_path / "run"
    assert main(["run", "stand", "--weights", str(tmp_path / "rough.yaml"), "--duration", "0.1",
                 "--no-replay", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert not metrics["fell"]
    assert (out / "terrain.png").is_file()


def test_a_bad_height_map_is_a_one_line_error_naming_its_field(tmp_path, capsys):
    (tmp_path / "t.yaml").write_text("terrain: {rough: [{file: nope.npy}]}\n")
    assert main(["run", "stand", "--weights", str(tmp_path / "t.yaml"), "--out",
                 str(tmp_path / "o")]) == 2
    assert "terrain.rough[0].file: no such height map 'nope.npy'" in capsys.readouterr().err
