"""DrakeReadableUrdf: meshes Drake cannot read become ones it can, once, or a primitive."""

import logging
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

EXTRA = "needs the robots extra: pip install -e '.[robots]'"
trimesh = pytest.importorskip("trimesh", reason=EXTRA)
collada = pytest.importorskip("collada", reason=EXTRA)

from pydrake.geometry import Box, GeometrySet, Mesh, Role, Sphere
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.robots import meshes
from drake_qmpc.robots.meshes import (
    FALLBACK_SPHERE_RADIUS,
    DrakeReadableUrdf,
    default_cache_dir,
)

# The box the COLLADA fixture holds, in its own unit (mm), and its colour.
LO_MM = np.array([10.0, -20.0, 5.0])
HI_MM = np.array([50.0, 20.0, 65.0])
RGB = (0.8, 0.2, 0.1)


def write_collada_box(path, *, meter=0.001, up_axis="Y_UP"):
    """A COLLADA box from LO_MM to HI_MM in units of ``meter`` with a coloured material.

    The up axis is declared Y_UP, as MeshLab writes over Z-up data: it must be ignored.
    """
    box = trimesh.creation.box(bounds=[LO_MM, HI_MM])
    mesh = collada.Collada()
    mesh.assetInfo.unitmeter = meter
    mesh.assetInfo.unitname = "millimeter" if meter == 0.001 else "unit"
    mesh.assetInfo.upaxis = up_axis
    effect = collada.material.Effect("effect0", [], "phong", diffuse=RGB + (1.0,))
    material = collada.material.Material("material0", "mymaterial", effect)
    mesh.effects.append(effect)
    mesh.materials.append(material)
    verts = collada.source.FloatSource("verts", box.vertices.ravel(), ("X", "Y", "Z"))
    normals = collada.source.FloatSource(
        "normals", box.face_normals.repeat(3, axis=0).ravel(), ("X", "Y", "Z"))
    geom = collada.geometry.Geometry(mesh, "geometry0", "box", [verts, normals])
    inputs = collada.source.InputList()
    inputs.addInput(0, "VERTEX", "#verts")
    inputs.addInput(1, "NORMAL", "#normals")
    indices = np.column_stack([box.faces.ravel(), np.arange(box.faces.size)]).ravel()
    geom.primitives.append(geom.createTriangleSet(indices, inputs, "materialref"))
    mesh.geometries.append(geom)
    matnode = collada.scene.MaterialNode("materialref", material, inputs=[])
    node = collada.scene.Node("node0", children=[collada.scene.GeometryNode(geom, [matnode])])
    mesh.scenes.append(collada.scene.Scene("scene0", [node]))
    mesh.scene = mesh.scenes[0]
    mesh.write(str(path))
    return path


def write_urdf(path, visuals, collisions=()):
    """A one-link URDF with the given <visual> and <collision> bodies (XML strings)."""
    body = "".join(f"<visual>{v}</visual>" for v in visuals)
    body += "".join(f"<collision>{c}</collision>" for c in collisions)
    path.write_text(
        '<?xml version="1.0"?>\n<robot name="r" xmlns:drake="http://drake.mit.edu">'
        '<material name="orange"><color rgba="1 0.5 0 1"/></material>'
        f'<link name="body"><inertial><mass value="1"/>'
        f'<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>{body}</link>'
        "</robot>"
    )
    return path


def load(urdf):
    """(plant, inspector, {body name: [illustration shapes]}) of a URDF in a fresh diagram."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant).AddModels(str(urdf))
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    shapes = {}
    ids = inspector.GetGeometryIds(GeometrySet(inspector.GetAllGeometryIds()), Role.kIllustration)
    for gid in ids:
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(gid))
        shapes.setdefault(body.name(), []).append(
            (inspector.GetShape(gid), inspector.GetPoseInFrame(gid)))
    return plant, inspector, shapes


def hull_bounds(mesh: Mesh):
    hull = mesh.GetConvexHull()
    v = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
    return v.min(axis=0), v.max(axis=0)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.delenv(meshes.CACHE_ENV, raising=False)
    return tmp_path / "cache"


def test_default_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(meshes.CACHE_ENV, str(tmp_path / "c"))
    assert default_cache_dir() == tmp_path / "c" / "meshes"
    monkeypatch.delenv(meshes.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert default_cache_dir() == tmp_path / "x" / "drake_qmpc" / "meshes"


def test_collada_visual_loads_in_drake_with_its_size_units_and_scale(tmp_path, cache):
    (tmp_path / "meshes").mkdir()
    write_collada_box(tmp_path / "meshes" / "box.dae")
    urdf = write_urdf(tmp_path / "r.urdf", [
        ('<geometry><mesh filename="package://pkg/meshes/box.dae" scale="2 2 2"/></geometry>'
         '<material name="orange"/>'),
    ])
    out = DrakeReadableUrdf(urdf, {"pkg": tmp_path}, cache_dir=cache)
    assert out.parent == cache / "urdf" and out.is_file()
    _, _, shapes = load(out)
    ((shape, _),) = shapes["body"]
    assert isinstance(shape, Mesh) and shape.extension() == ".gltf"
    np.testing.assert_allclose(shape.scale3(), [2, 2, 2])
    # mm -> m by the COLLADA unit; Y_UP ignored (ROS); glTF's Y-up undone by Drake.
    lo, hi = hull_bounds(Mesh(shape.source().path()))
    np.testing.assert_allclose(lo, LO_MM / 1000, atol=1e-6)
    np.testing.assert_allclose(hi, HI_MM / 1000, atol=1e-6)
    # The COLLADA material's colour is kept (in linear light, as glTF wants it).
    material = trimesh.load(shape.source().path(), force="scene").geometry
    (geometry,) = material.values()
    linear = ((np.array(RGB) + 0.055) / 1.055) ** 2.4
    np.testing.assert_allclose(geometry.visual.material.baseColorFactor[:3] / 255, linear,
                               atol=2 / 255)


def test_uncoloured_stl_visual_gets_the_urdf_material_colour(tmp_path, cache):
    trimesh.creation.box(bounds=[[0, 0, 0], [0.1, 0.2, 0.3]]).export(tmp_path / "part.stl")
    urdf = write_urdf(tmp_path / "r.urdf", [
        '<geometry><mesh filename="part.stl"/></geometry><material name="orange"/>',
    ], collisions=['<geometry><mesh filename="part.stl"/></geometry>'])
    out = DrakeReadableUrdf(urdf, cache_dir=cache)
    _, _, shapes = load(out)  # an STL collision would stop Parser
    ((shape, _),) = shapes["body"]
    lo, hi = hull_bounds(Mesh(shape.source().path()))
    np.testing.assert_allclose(hi - lo, [0.1, 0.2, 0.3], atol=1e-6)
    (geometry,) = trimesh.load(shape.source().path(), force="scene").geometry.values()
    np.testing.assert_allclose(geometry.visual.material.baseColorFactor[:3] / 255,
                               [1.0, ((0.5 + 0.055) / 1.055) ** 2.4, 0.0], atol=2 / 255)
    collision = ET.parse(out).find(".//collision/geometry/mesh").get("filename")
    assert collision.endswith(".obj")
    dropped = DrakeReadableUrdf(urdf, cache_dir=cache, drop_collisions=True)
    assert ET.parse(dropped).find(".//collision") is None


def test_second_call_uses_the_cache_and_a_changed_source_converts_again(
        tmp_path, cache, monkeypatch):
    dae = write_collada_box(tmp_path / "box.dae")
    urdf = write_urdf(tmp_path / "r.urdf", ['<geometry><mesh filename="box.dae"/></geometry>'])
    first = DrakeReadableUrdf(urdf, cache_dir=cache)
    (converted,) = cache.glob("box-*.gltf")
    mtime = converted.stat().st_mtime_ns
    calls = []
    real_convert = meshes.convert_mesh
    monkeypatch.setattr(meshes, "convert_mesh", lambda *a: calls.append(a) or real_convert(*a))
    assert DrakeReadableUrdf(urdf, cache_dir=cache) == first
    assert calls == [] and converted.stat().st_mtime_ns == mtime
    assert not list(cache.glob("**/*.tmp"))

    write_collada_box(dae, meter=0.002)  # same name, new content: twice the size
    second = DrakeReadableUrdf(urdf, cache_dir=cache)
    assert len(calls) == 1 and second != first
    _, _, shapes = load(second)
    ((shape, _),) = shapes["body"]
    lo, hi = hull_bounds(Mesh(shape.source().path()))
    np.testing.assert_allclose(hi - lo, 2 * (HI_MM - LO_MM) / 1000, atol=1e-6)


def test_corrupt_mesh_warns_once_and_becomes_a_sphere(tmp_path, cache, caplog):
    (tmp_path / "broken.dae").write_text("<COLLADA><library_geometries><geometry>")
    write_collada_box(tmp_path / "good.dae")
    urdf = write_urdf(tmp_path / "r.urdf", [
        '<geometry><mesh filename="broken.dae"/></geometry>',
        '<origin xyz="0 0 1"/><geometry><mesh filename="broken.dae"/></geometry>',
        '<geometry><mesh filename="good.dae"/></geometry>',
    ])
    with caplog.at_level(logging.WARNING, logger="drake_qmpc.robots.meshes"):
        out = DrakeReadableUrdf(urdf, cache_dir=cache)
    warnings = [r for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 1 and "broken.dae" in warnings[0].getMessage()
    assert "\n" not in warnings[0].getMessage()
    _, _, shapes = load(out)
    kinds = sorted(type(s).__name__ for s, _ in shapes["body"])
    assert kinds == ["Mesh", "Sphere", "Sphere"]
    sphere = next(s for s, _ in shapes["body"] if isinstance(s, Sphere))
    assert sphere.radius() == FALLBACK_SPHERE_RADIUS


def test_missing_mesh_and_unknown_package_become_spheres_with_one_warning_each(
        tmp_path, cache, caplog):
    urdf = write_urdf(tmp_path / "r.urdf", [
        '<geometry><mesh filename="nowhere.dae"/></geometry>',
        '<geometry><mesh filename="nowhere.obj"/></geometry>',
        '<geometry><mesh filename="package://nopkg/a.dae"/></geometry>',
    ])
    with caplog.at_level(logging.WARNING, logger="drake_qmpc.robots.meshes"):
        out = DrakeReadableUrdf(urdf, cache_dir=cache)
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 3
    assert any("nowhere.dae" in m for m in messages) and any("nopkg" in m for m in messages)
    _, _, shapes = load(out)
    assert [type(s).__name__ for s, _ in shapes["body"]] == ["Sphere"] * 3


def test_mesh_read_but_not_exported_becomes_a_box_of_its_bounds(
        tmp_path, cache, caplog, monkeypatch):
    write_collada_box(tmp_path / "box.dae")
    urdf = write_urdf(tmp_path / "r.urdf", [
        ('<origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/>'
         '<geometry><mesh filename="box.dae" scale="2 2 2"/></geometry>'),
    ])

    def fail(*args, **kwargs):
        raise RuntimeError("export failed")

    monkeypatch.setattr("trimesh.exchange.gltf.export_gltf", fail)
    with caplog.at_level(logging.WARNING, logger="drake_qmpc.robots.meshes"):
        out = DrakeReadableUrdf(urdf, cache_dir=cache)
    assert len(caplog.records) == 1
    _, _, shapes = load(out)
    ((shape, X_BG),) = shapes["body"]
    assert isinstance(shape, Box)
    np.testing.assert_allclose([shape.width(), shape.depth(), shape.height()],
                               2 * (HI_MM - LO_MM) / 1000, atol=1e-9)
    centre = 2 * (LO_MM + HI_MM) / 2 / 1000  # in the visual frame, turned 90 deg about z
    np.testing.assert_allclose(X_BG.translation(), [1 - centre[1], centre[0], centre[2]],
                               atol=1e-6)


def test_bad_urdf_is_a_clear_error(tmp_path, cache):
    from drake_qmpc.errors import ConfigError

    with pytest.raises(ConfigError, match="not found"):
        DrakeReadableUrdf(tmp_path / "none.urdf", cache_dir=cache)
    (tmp_path / "bad.urdf").write_text("<robot><link>")
    with pytest.raises(ConfigError, match="not valid XML"):
        DrakeReadableUrdf(tmp_path / "bad.urdf", cache_dir=cache)


@pytest.fixture(scope="module")
def erd():
    pytest.importorskip("cmeel", reason=EXTRA)
    from drake_qmpc.errors import ConfigError

    try:
        return meshes.example_robot_data_package_paths()
    except ConfigError as e:
        pytest.skip(str(e))


def test_go1_loads_in_drake_with_its_meshes_on_every_leg_link(erd):
    # In the cache every run of go1 uses (default_cache_dir): the conversion, paid once a
    # machine, is shared with the closed-loop tests of go1; a fresh cache converts here.
    urdf = erd["example-robot-data"] / "robots/go1_description/urdf/go1.urdf"
    out = DrakeReadableUrdf(urdf, erd)
    assert "package://" not in out.read_text()
    _, _, shapes = load(out)
    for leg in ("FL", "FR", "RL", "RR"):
        for part in ("hip", "thigh", "calf"):
            mesh_shapes = [s for s, _ in shapes[f"{leg}_{part}"] if isinstance(s, Mesh)]
            assert mesh_shapes and all(s.extension() == ".gltf" for s in mesh_shapes)
    (trunk,) = [s for s, _ in shapes["trunk"] if isinstance(s, Mesh)]
    lo, hi = hull_bounds(Mesh(trunk.source().path()))
    # Go1's trunk: 0.43 m long, 0.19 m wide, 0.13 m high, Z up (its COLLADA says Y_UP).
    np.testing.assert_allclose(hi - lo, [0.431, 0.194, 0.131], atol=0.003)
    assert os.path.getsize(trunk.source().path()) < 20e6
