"""Visual meshes Drake can read, made once from those it cannot (COLLADA, STL, ...).

Many published quadruped URDFs (Unitree's, ANYbotics', IIT's) draw their links with COLLADA
(``.dae``) files, and some with STL. Every Drake consumer of a visual mesh reads ``.obj`` and
``.gltf`` (Meshcat, RenderEngineVtk/Gl, the convex hull of ``Mesh.GetConvexHull``); the rest are
ignored by the renderers and make ``Parser`` fail where a collision uses them. ``DrakeReadableUrdf``
returns a copy of a URDF whose every mesh is one of those two, converting each other mesh once
into a cache folder with ``trimesh`` (and ``pycollada`` for COLLADA), the ``robots`` extra:

- a visual mesh becomes a glTF file with its buffers and images embedded (one file is the whole
  mesh), keeping its own materials, colours and textures; one that has none (STL, an uncoloured
  COLLADA) gets the colour of its URDF ``<material>``, which Drake does not apply to a glTF;
- a collision mesh (STL) becomes a plain OBJ of its triangles.

Coordinates and units follow ROS (rviz, Gazebo), which these files were made for: the COLLADA
``<unit meter=...>`` is applied, the ``<up_axis>`` is not (MeshLab writes ``Y_UP`` over data that
is Z-up in the link frame). glTF is Y-up by its specification and Drake turns its +Y into +Z, so
the converted data is turned the other way first: Drake shows it where the source was. The
URDF's ``<mesh scale=...>`` and ``<origin>`` are kept as written.

A mesh that cannot be converted (missing, corrupt, a trimesh error) becomes a box of its bounding
size when that is known, else a small sphere, with one warning line naming the file.

The cache is keyed by the content of the source (and of the textures it names), so a changed
source is converted again; files are written atomically, so concurrent runs can share it. It lives
in ``$DRAKE_QMPC_CACHE_DIR/meshes``, else ``$XDG_CACHE_HOME/drake_qmpc/meshes``, else
``~/.cache/drake_qmpc/meshes``.
"""

from __future__ import annotations

import hashlib
import io
import logging
import os
import re
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np

from drake_qmpc.core.so3 import rpy_to_rotation
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.mesh_conversion import MeshConversionError, convert_mesh

__all__ = [
    "CACHE_ENV",
    "DrakeReadableMesh",
    "DrakeReadableUrdf",
    "default_cache_dir",
    "example_robot_data_package_paths",
]

# The environment variable naming the project's cache root (meshes go in its ``meshes/``).
CACHE_ENV = "DRAKE_QMPC_CACHE_DIR"

# Read by every Drake consumer of a visual mesh (Meshcat, the VTK and GL render engines).
VISUAL_SUFFIXES = frozenset({".obj", ".gltf"})
# Read by Drake's proximity engine (convex hulls, hydroelastic meshes).
COLLISION_SUFFIXES = frozenset({".obj", ".gltf", ".vtk"})

# Bump when the conversion's output changes: entries made by another version are not reused.
_CONVERTER_VERSION = b"drake_qmpc-meshes-2"
# Drake's default diffuse colour, for a mesh that has no colour of its own nor a URDF material.
DEFAULT_RGBA = (0.9, 0.9, 0.9, 1.0)
# Radius of the sphere that stands for a mesh whose size is unknown [m].
FALLBACK_SPHERE_RADIUS = 0.02

_log = logging.getLogger(__name__)


def default_cache_dir() -> Path:
    """The folder converted meshes and rewritten URDFs are kept in (see the module docstring)."""
    root = os.environ.get(CACHE_ENV)
    if root:
        return Path(root).expanduser() / "meshes"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "drake_qmpc" / "meshes"


def example_robot_data_package_paths() -> dict[str, Path]:
    """The package map of the installed ``example-robot-data`` (PyPI, the ``robots`` extra).

    Returns:
        ``{"example-robot-data": <its share folder>}``, the root its URDFs' ``package://`` URIs
        name, e.g. ``<root>/robots/go1_description/urdf/go1.urdf``.

    Raises:
        ConfigError: the distribution is not installed (``pip install -e '.[robots]'``).
    """
    try:
        dist = distribution("example-robot-data")
    except PackageNotFoundError:
        raise ConfigError(
            "example-robot-data is not installed: pip install -e '.[robots]'"
        ) from None
    root = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))
    if not (root / "robots").is_dir():
        raise ConfigError(f"example-robot-data is installed but has no robots folder at {root}")
    return {"example-robot-data": root}


# ----------------------------------------------------------------------------------------------
# One mesh


def DrakeReadableMesh(
    path: Path | str,
    *,
    cache_dir: Path | str | None = None,
    rgba: tuple[float, float, float, float] | None = None,
    geometry_only: bool = False,
) -> Path:
    """The path of a mesh file Drake reads with the same shape, converting ``path`` if needed.

    A ``.obj`` or ``.gltf`` is returned as it is. Any other file trimesh reads is converted once
    into ``cache_dir`` (see the module docstring for axes and units): to a glTF with embedded
    buffers and images for a visual, to a plain OBJ for ``geometry_only``. A second call with
    the same content returns the cached file without reading the source with trimesh.

    Args:
        path: the source mesh file.
        cache_dir: where converted files are kept; default ``default_cache_dir()``.
        rgba: colour of a mesh that has none of its own (an STL, an uncoloured COLLADA), as the
            URDF's ``<material>`` would give it; default ``DEFAULT_RGBA``. A glTF's own
            materials are what Drake draws, so the colour is written into the file.
        geometry_only: write the triangles only (OBJ), as a collision mesh needs.

    Returns:
        An absolute path to a ``.obj`` or ``.gltf`` file.

    Raises:
        MeshConversionError: the file is missing, unreadable, or holds no triangles.
    """
    source = Path(path).expanduser().resolve()
    if source.suffix.lower() in VISUAL_SUFFIXES:
        if not source.is_file():
            raise MeshConversionError(f"mesh file not found: {source}")
        return source
    cache = Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()
    rgba = tuple(float(c) for c in (DEFAULT_RGBA if rgba is None else rgba))
    if len(rgba) != 4:
        raise ValueError(f"rgba must have 4 entries, got {rgba}")
    variant = b"geometry" if geometry_only else f"rgba {rgba!r}".encode()
    try:
        digest = _source_digest(source, variant)
    except OSError as e:
        raise MeshConversionError(f"cannot read mesh {source}: {e.strerror or e}") from None
    target = cache / f"{_safe_stem(source)}-{digest[:20]}{'.obj' if geometry_only else '.gltf'}"
    if target.is_file():
        return target.resolve()
    data = convert_mesh(source, None if geometry_only else rgba)
    cache.mkdir(parents=True, exist_ok=True)
    _write_atomically(target, data)
    return target.resolve()


def _source_digest(source: Path, variant: bytes) -> str:
    """sha256 of the converter version, the variant, the source's bytes and its images'."""
    data = source.read_bytes()
    h = hashlib.sha256(_CONVERTER_VERSION)
    h.update(variant)
    h.update(data)
    if source.suffix.lower() == ".dae":
        for name in re.findall(rb"<init_from>\s*([^<]+?)\s*</init_from>", data):
            image = source.parent / unquote(name.decode("utf-8", "replace"))
            if image.is_file():
                h.update(image.read_bytes())
    return h.hexdigest()


def _safe_stem(source: Path) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", source.stem)[:60] or "mesh"


def _write_atomically(target: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; a cache file is not secret
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# ----------------------------------------------------------------------------------------------
# A URDF


@dataclass
class _Failure:
    """What a mesh that could not be converted is replaced with."""

    bounds: np.ndarray | None


def DrakeReadableUrdf(
    urdf_path: Path | str,
    package_paths: dict[str, Path | str] | None = None,
    *,
    cache_dir: Path | str | None = None,
    drop_collisions: bool = False,
) -> Path:
    """The path of a copy of a URDF that Drake loads with its real visual meshes.

    Every ``<visual>`` mesh Drake cannot read is converted once (``DrakeReadableMesh``); one
    that cannot be converted becomes a box of its bounding size (when trimesh could read it) or
    a sphere of ``FALLBACK_SPHERE_RADIUS``, with one warning line (logger
    ``drake_qmpc.robots.meshes``) per such file. ``<collision>`` meshes are kept as they are
    when Drake's proximity engine reads them; others (STL) are converted to OBJ geometry, or
    dropped with a warning when that fails, so that ``Parser`` does not stop on them. Every mesh
    reference of the copy is an absolute ``file://`` URI, so it needs no package map; the rest
    of the URDF (joints, inertias, materials, ``drake:`` tags) is unchanged.

    Args:
        urdf_path: the URDF file.
        package_paths: package name -> its root folder, for ``package://NAME/...`` URIs (e.g.
            ``example_robot_data_package_paths()``). Relative mesh paths are taken relative to
            the URDF's folder, as Drake does.
        cache_dir: where converted meshes and the rewritten URDF are kept; default
            ``default_cache_dir()``.
        drop_collisions: remove every ``<collision>`` element, for a caller that adds its own
            contact geometry (and so spares Drake the convex hulls of large meshes).

    Returns:
        The absolute path of the rewritten URDF in ``cache_dir/urdf/`` (named by its content,
        so one source and set of meshes always gives the same file).

    Raises:
        ConfigError: the URDF is missing or is not XML. A bad mesh never raises.
    """
    urdf = Path(urdf_path).expanduser().resolve()
    cache = Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()
    packages = {name: Path(p).expanduser().resolve() for name, p in (package_paths or {}).items()}
    if not urdf.is_file():
        raise ConfigError(f"URDF not found: {urdf}")
    try:
        text = urdf.read_bytes()
        for prefix, uri in _namespaces(text):
            ET.register_namespace(prefix, uri)
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise ConfigError(f"URDF {urdf} is not valid XML: {e}") from None

    meshes = _UrdfMeshes(urdf, packages, cache, root)
    for parent in root.iter():
        for element in list(parent):
            if element.tag not in ("visual", "collision"):
                continue
            if element.tag == "collision" and drop_collisions:
                parent.remove(element)
                continue
            geometry = element.find("geometry")
            mesh = geometry.find("mesh") if geometry is not None else None
            if mesh is None or not mesh.get("filename"):
                continue
            result = meshes.readable(element, mesh)
            if isinstance(result, Path):
                mesh.set("filename", result.as_uri())
            elif element.tag == "visual":
                _replace_with_primitive(element, geometry, mesh, result.bounds)
            else:
                parent.remove(element)

    out = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    digest = hashlib.sha256(out).hexdigest()[:20]
    target = cache / "urdf" / f"{_safe_stem(urdf)}-{digest}.urdf"
    if not target.is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        _write_atomically(target, out)
    return target.resolve()


class _UrdfMeshes:
    """The meshes of one URDF made readable: each source converted once, each file that
    fails warned about once (logger ``drake_qmpc.robots.meshes``)."""

    def __init__(self, urdf: Path, packages: dict[str, Path], cache: Path, root: ET.Element):
        self.urdf, self.packages, self.cache = urdf, packages, cache
        self.named_rgba = {m.get("name"): _color(m) for m in root.findall("material")
                           if m.get("name")}
        self.converted: dict[tuple[Path, tuple | None], Path | _Failure] = {}
        self.warned: set[Path | str] = set()

    def readable(self, element: ET.Element, mesh: ET.Element) -> Path | _Failure:
        """The file Drake reads for the ``<mesh>`` of a ``<visual>`` or ``<collision>``
        ``element``: the source itself, its converted copy, or what stands for it."""
        is_visual = element.tag == "visual"
        source = _resolve(mesh.get("filename"), self.urdf.parent, self.packages)
        if source is None:
            name = mesh.get("filename")
            if name not in self.warned:
                self.warned.add(name)
                _log.warning(
                    "mesh %s in %s names a package not in package_paths (%s); %s", name,
                    self.urdf.name, ", ".join(sorted(self.packages)) or "none given",
                    "drawn as a primitive shape instead" if is_visual
                    else "its collision geometry is dropped")
            return _Failure(None)
        rgba = _visual_rgba(element, self.named_rgba) if is_visual else None
        readable = VISUAL_SUFFIXES if is_visual else COLLISION_SUFFIXES
        if source.suffix.lower() in readable and source.is_file():
            return source
        return self.convert(source, rgba)

    def convert(self, source: Path, rgba: tuple | None) -> Path | _Failure:
        """``source`` converted once (a visual for an ``rgba``, else a collision)."""
        key = (source, rgba)
        if key not in self.converted:
            try:
                self.converted[key] = DrakeReadableMesh(
                    source, cache_dir=self.cache, rgba=rgba, geometry_only=rgba is None)
            except MeshConversionError as e:
                self.converted[key] = _Failure(e.bounds)
                if source not in self.warned:
                    self.warned.add(source)
                    _log.warning("%s; %s", e, "its visual is drawn as a primitive shape instead"
                                 if rgba is not None else "its collision geometry is dropped")
        return self.converted[key]


def _namespaces(text: bytes) -> list[tuple[str, str]]:
    """The (prefix, uri) of each ``xmlns:prefix`` declaration, so a rewrite keeps ``drake:``."""
    found = []
    for _, (prefix, uri) in ET.iterparse(io.BytesIO(text), events=("start-ns",)):
        if prefix:
            found.append((prefix, uri))
    return found


def _color(material: ET.Element) -> tuple[float, ...] | None:
    color = material.find("color")
    if color is None or not color.get("rgba"):
        return None
    try:
        values = tuple(float(v) for v in color.get("rgba").split())
    except ValueError:
        return None
    return values if len(values) == 4 else None


def _visual_rgba(visual: ET.Element, named: dict[str, tuple | None]) -> tuple[float, ...]:
    """The colour a URDF gives a visual: its material's own, else the named one's, else Drake's."""
    material = visual.find("material")
    if material is None:
        return DEFAULT_RGBA
    return _color(material) or named.get(material.get("name")) or DEFAULT_RGBA


def _resolve(filename: str, base: Path, packages: dict[str, Path]) -> Path | None:
    """The file a URDF mesh URI names, or None for a package not in ``packages``."""
    uri = urlparse(filename)
    if uri.scheme == "package":
        if uri.netloc not in packages:
            return None
        return (packages[uri.netloc] / unquote(uri.path).lstrip("/")).resolve()
    if uri.scheme == "file":
        return Path(unquote(uri.path)).resolve()
    return (base / filename).resolve()


def _replace_with_primitive(visual: ET.Element, geometry: ET.Element, mesh: ET.Element,
                            bounds: np.ndarray | None) -> None:
    """Swap a visual's ``<mesh>`` for a box of its scaled bounds, or a small sphere."""
    index = list(geometry).index(mesh)
    geometry.remove(mesh)
    if bounds is None:
        shape = ET.Element("sphere", radius=f"{FALLBACK_SPHERE_RADIUS:g}")
    else:
        scale = _floats(mesh.get("scale"), 3, default=1.0)
        lo, hi = scale * bounds[0], scale * bounds[1]
        size = np.maximum(np.abs(hi - lo), 1e-4)
        shape = ET.Element("box", size=" ".join(f"{v:.6g}" for v in size))
        # A URDF box is centred on the visual's origin: move the origin to the mesh's centre.
        origin = visual.find("origin")
        if origin is None:
            origin = ET.Element("origin")
            visual.insert(0, origin)
        xyz = _floats(origin.get("xyz"), 3, default=0.0)
        rpy = _floats(origin.get("rpy"), 3, default=0.0)
        p_VC = xyz + rpy_to_rotation(rpy) @ ((lo + hi) / 2)  # the box centre in the link
        origin.set("xyz", " ".join(f"{v:.6g}" for v in p_VC))
        origin.set("rpy", " ".join(f"{v:.9g}" for v in rpy))
    shape.tail = mesh.tail
    geometry.insert(index, shape)


def _floats(text: str | None, n: int, default: float) -> np.ndarray:
    if not text:
        return np.full(n, default)
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        return np.full(n, default)
    if not values:
        return np.full(n, default)
    return np.full(n, values[0]) if len(values) == 1 else np.asarray(values[:n], dtype=float)

