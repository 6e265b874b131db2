"""One mesh file converted to what Drake reads, with ``trimesh`` (and ``pycollada`` for
COLLADA), the ``robots`` extra: a glTF with its buffers and images embedded for a visual,
a plain OBJ of its triangles for a collision.

The COLLADA ``<unit meter=...>`` is applied, the ``<up_axis>`` is not; the data is turned
from Drake's Z-up to glTF's Y-up; a mesh without colours of its own is painted in the URDF
material's. :mod:`drake_qmpc.robots.meshes` says why, and caches what is made here.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from drake_qmpc.errors import QmpcError

# glTF's +Y is Drake's +Z: p_gltf = R_x(-90 deg) p_drake.
_Z_UP_TO_GLTF = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


class MeshConversionError(QmpcError, RuntimeError):
    """A mesh could not be read or converted.

    Attributes:
        bounds: (2, 3) lower and upper corners of the mesh in its own frame and units [m], or
            None when the mesh could not be read at all.
    """

    def __init__(self, message: str, bounds: np.ndarray | None = None):
        super().__init__(message)
        self.bounds = bounds


def _collada_meter(source: Path) -> float:
    """The length of the COLLADA file's unit in meters (1 when the file names none)."""
    with open(source, "rb") as f:
        head = f.read(1 << 16)  # <asset> comes first
    m = re.search(rb"<unit\b[^>]*\bmeter\s*=\s*[\"']([^\"']+)[\"']", head)
    if m is None:
        return 1.0
    try:
        meter = float(m.group(1))
    except ValueError:
        return 1.0
    return meter if np.isfinite(meter) and meter > 0 else 1.0


def _has_appearance(scene) -> bool:
    """Whether any geometry of a trimesh scene carries colours, a material or a texture."""
    for geometry in scene.geometry.values():
        visual = getattr(geometry, "visual", None)
        if visual is not None and visual.kind is not None:
            return True
    return False


def _load_scene(source: Path):
    """``source`` as a trimesh scene in meters.

    Raises:
        MeshConversionError: the file is missing, unreadable or holds no triangles.
    """
    if not source.is_file():
        raise MeshConversionError(f"mesh file not found: {source}")
    try:
        import trimesh
    except ImportError:
        raise MeshConversionError(
            f"cannot convert {source.name}: trimesh is missing (pip install -e '.[robots]')"
        ) from None
    try:
        scene = trimesh.load(str(source), force="scene")
    except Exception as e:  # noqa: BLE001 -- trimesh and pycollada raise many kinds on a bad file
        raise MeshConversionError(f"cannot read mesh {source}: {type(e).__name__}: {e}") from None
    if not any(len(getattr(g, "faces", ())) for g in scene.geometry.values()):
        raise MeshConversionError(f"mesh {source} holds no triangles")
    if source.suffix.lower() == ".dae":
        meter = _collada_meter(source)
        if meter != 1.0:
            scene = scene.scaled(meter)
    return scene


def mesh_bounds(source: Path) -> np.ndarray:
    """The (2, 3) lower and upper corners of the mesh file ``source`` in its own frame [m]
    (the COLLADA unit applied, as :func:`convert_mesh` reads it).

    Raises:
        MeshConversionError: the file is missing, unreadable or holds no triangles, or
            trimesh is not installed.
    """
    return np.asarray(_load_scene(source).bounds, dtype=float)


def convert_mesh(source: Path, rgba: tuple[float, ...] | None) -> bytes:
    """The bytes of the Drake-readable copy of ``source``: glTF, or OBJ when ``rgba`` is None.

    Raises:
        MeshConversionError: the file is missing, unreadable, holds no triangles, or its
            export failed (then with its bounds).
    """
    scene = _load_scene(source)
    bounds = np.asarray(scene.bounds, dtype=float)
    try:
        if rgba is None:
            from trimesh.exchange.obj import export_obj

            mesh = scene.to_mesh() if hasattr(scene, "to_mesh") else scene.dump(concatenate=True)
            text = export_obj(
                mesh, include_normals=True, include_color=False, include_texture=False,
                write_texture=False,
            )
            return text.encode()
        from trimesh.exchange.gltf import export_gltf

        if not _has_appearance(scene):
            scene = _painted(scene, rgba)
        scene.apply_transform(_Z_UP_TO_GLTF)
        files = export_gltf(scene, embed_buffers=True, include_normals=True,
                            tree_postprocessor=_linear_base_colors)
        (data,) = files.values()
        return bytes(data)
    except Exception as e:  # noqa: BLE001 -- a failed export still knows the mesh's size
        raise MeshConversionError(
            f"cannot convert mesh {source}: {type(e).__name__}: {e}", bounds
        ) from None


def _linear_base_colors(tree: dict) -> None:
    """Write the glTF's material colours in linear light, as its specification reads them.

    COLLADA diffuse colours and URDF rgba are display (sRGB) values: rviz, Gazebo and Drake's
    own Meshcat materials show them as they are. A glTF viewer decodes ``baseColorFactor`` as
    linear, so without this a (0.45, 0.53, 0.67) grey-blue would show as a near white.
    """
    for material in tree.get("materials", []):
        pbr = material.get("pbrMetallicRoughness", {})
        if "baseColorFactor" in pbr:
            rgb = np.clip(np.asarray(pbr["baseColorFactor"][:3], dtype=float), 0.0, 1.0)
            linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
            pbr["baseColorFactor"] = [float(v) for v in linear] + list(pbr["baseColorFactor"][3:])


def _painted(scene, rgba: tuple[float, ...]):
    """One mesh of ``scene`` in one matte colour, its normals split only at sharp edges.

    CAD exports (MeshLab's COLLADA, STL) give each triangle corner its own normal; sharing the
    vertices where the surface is smooth makes the file several times smaller, the look the same.
    """
    import trimesh

    mesh = scene.to_mesh() if hasattr(scene, "to_mesh") else scene.dump(concatenate=True)
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    mesh = mesh.smooth_shaded
    mesh.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.PBRMaterial(
            name="urdf_material",
            baseColorFactor=[float(c) for c in rgba],
            metallicFactor=0.0,
            roughnessFactor=1.0,
        )
    )
    return trimesh.Scene(mesh)
