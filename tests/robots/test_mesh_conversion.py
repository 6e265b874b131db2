"""convert_mesh (robots/mesh_conversion.py): one mesh's bytes Drake reads, or an error that
knows the mesh's size."""

import io

import numpy as np
import pytest

EXTRA = "needs the robots extra: pip install -e '.[robots]'"
trimesh = pytest.importorskip("trimesh", reason=EXTRA)

from drake_qmpc.robots.mesh_conversion import MeshConversionError, convert_mesh

LO, HI = np.array([0.1, -0.2, 0.05]), np.array([0.5, 0.2, 0.65])


@pytest.fixture
def stl(tmp_path):
    path = tmp_path / "box.stl"
    trimesh.creation.box(bounds=[LO, HI]).export(path)
    return path


def test_a_collision_is_an_obj_of_its_triangles_and_a_visual_a_gltf(stl):
    obj = trimesh.load(io.BytesIO(convert_mesh(stl, None)), file_type="obj", force="mesh")
    np.testing.assert_allclose(obj.bounds, [LO, HI], atol=1e-9)
    gltf = convert_mesh(stl, (1.0, 0.5, 0.0, 1.0))
    assert gltf.startswith(b"{") and b'"baseColorFactor"' in gltf


def test_a_failed_export_raises_with_the_meshs_bounds(stl, monkeypatch):
    def fail(*args, **kwargs):
        raise RuntimeError("export failed")

    monkeypatch.setattr("trimesh.exchange.gltf.export_gltf", fail)
    with pytest.raises(MeshConversionError, match="export failed") as err:
        convert_mesh(stl, (1.0, 1.0, 1.0, 1.0))
    np.testing.assert_allclose(err.value.bounds, [LO, HI], atol=1e-9)
    with pytest.raises(MeshConversionError, match="not found") as err:
        convert_mesh(stl.with_name("missing.stl"), None)
    assert err.value.bounds is None
