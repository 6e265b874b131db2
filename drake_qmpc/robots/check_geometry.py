"""The feet and the base box of a robot against its URDF: check 5 of
:func:`drake_qmpc.robots.check.CheckRobot`, and the stance as points for its picture.

- the feet at the stance in the base frame, mirrored left-right and level;
- each foot sphere (``foot_radius`` at the foot frame, with ``foot_offset``) where the URDF's
  collision sphere of the foot's link is; with ``replace_collision: false`` the URDF's own
  foot geometry is what touches the ground, so a foot without one is an error;
- ``base_box`` (with ``replace_collision``) against the largest collision geometry the URDF
  gives the base's links (a box, cylinder or sphere; a mesh by its bounds, read with trimesh,
  the ``robots`` extra);
- the base's contact geometry above the ground at the stance (else the fall monitor sees body
  contact at once), the feet below it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Sphere

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.core.so3 import rpy_to_rotation
from drake_qmpc.robots.loading import AddedQuadruped
from drake_qmpc.robots.mesh_conversion import MeshConversionError, mesh_bounds
from drake_qmpc.robots.spec import RobotSpec, example_robot_data_root, resolve_urdf

__all__ = ["base_contact_boxes", "check_base_box", "check_feet", "stance_frames"]

#: What a check returns: (level, robot YAML field, message) per finding, the fields of
#: :class:`drake_qmpc.robots.check.Finding`.
Found = list[tuple[str, str, str]]

#: Left and right feet mirror each other, and the feet are level, within this [m].
SYMMETRY_TOLERANCE = 0.005
#: A foot sphere is where the URDF's is within this (center and radius) [m].
FOOT_TOLERANCE = 0.002
#: ``base_box`` is clearly off the URDF's base geometry beyond this ratio of sizes, or a
#: center farther than this fraction of the largest size.
BOX_RATIO = 1.3
BOX_OFFSET = 0.2
#: Below this clearance of the base's contact geometry above the ground at the stance, a
#: warning (a crouch or a step puts the body on the ground) [m].
CLEARANCE_WARNING = 0.03


def _xyz(p) -> str:
    return "(" + ", ".join(f"{float(v):+.3f}" for v in p) + ")"


def stance_frames(plant, context, model) -> dict[str, list[tuple[str, tuple[float, ...]]]]:
    """Per leg, its joints' and foot center's names and positions in the base frame at the
    standing state in ``context`` [m]."""
    frame_B = plant.GetBodyByName(model.base_body).body_frame()
    legs = {}
    for leg in model.legs:
        points = []
        for name in leg.joints:
            frame = plant.GetJointByName(name).frame_on_child()
            points.append((name, tuple(frame.CalcPose(context, frame_B).translation())))
        frame = plant.GetFrameByName(leg.foot_frame)
        points.append((leg.foot_frame, tuple(frame.CalcPose(context, frame_B).translation())))
        legs[leg.name] = points
    return legs


# ---------------------------------------------------------------------------------------
# The feet.


def check_feet(spec: RobotSpec, added: AddedQuadruped, context, urdf: ET.Element,
               legs: dict) -> Found:
    """The feet's positions, symmetry and level, and the foot spheres against the URDF's.

    Args:
        spec, added: the robot and its plant; context: the plant's, standing; urdf: the
            URDF's root element; legs: :func:`stance_frames`.
    """
    feet = np.array([legs[leg][-1][1] for leg in LEG_NAMES])
    found = []
    for a, b in ((0, 1), (2, 3)):
        off = np.abs(feet[a] - feet[b] * np.array([1.0, -1.0, 1.0]))
        if np.max(off) > SYMMETRY_TOLERANCE:
            found.append(("WARNING", "legs", (
                f"{LEG_NAMES[a]} {_xyz(feet[a])} and {LEG_NAMES[b]} {_xyz(feet[b])} m are not "
                f"mirror images left-right ({np.max(off) * 1e3:.0f} mm off)")))
    high = feet[:, 2] - np.min(feet[:, 2])
    if np.max(high) > SYMMETRY_TOLERANCE:
        i = int(np.argmax(high))
        found.append(("WARNING", "stance", (
            f"the feet are not level: {LEG_NAMES[i]} is {high[i] * 1e3:.0f} mm above the "
            "lowest foot (the robot stands on the lowest ones)")))
    found += _check_foot_spheres(spec, added, context, urdf)
    if all(level == "OK" for level, _, _ in found):
        found.insert(0, ("OK", "legs.*.foot_frame", (
            "feet in the base frame at the stance "
            + ", ".join(f"{leg} {_xyz(p)}" for leg, p in zip(LEG_NAMES, feet))
            + " m: mirrored left-right and level")))
    return found


def _urdf_links(urdf: ET.Element) -> dict[str, ET.Element]:
    return {link.get("name"): link for link in urdf.iter("link")}


def _collisions(link: ET.Element | None):
    """A URDF link's collisions: (geometry element, its pose's xyz, rpy in the link)."""
    if link is None:
        return
    for collision in link.findall("collision"):
        geometry = collision.find("geometry")
        if geometry is None or not len(geometry):
            continue
        origin = collision.find("origin")
        xyz = _floats(origin.get("xyz") if origin is not None else None)
        rpy = _floats(origin.get("rpy") if origin is not None else None)
        yield geometry[0], xyz, rpy


def _floats(text: str | None) -> np.ndarray:
    try:
        values = [float(v) for v in (text or "").split()]
    except ValueError:
        values = []
    return np.array(values if len(values) == 3 else [0.0, 0.0, 0.0])


def _check_foot_spheres(spec: RobotSpec, added: AddedQuadruped, context, urdf: ET.Element
                        ) -> Found:
    plant, model = added.plant, added.model
    links = _urdf_links(urdf)
    found, kinds = [], set()
    for leg in model.legs:
        frame = plant.GetFrameByName(leg.foot_frame)
        body = frame.body()
        p_foot = frame.CalcPose(context, body.body_frame()).translation()
        spheres, others = [], []
        for other in plant.GetBodiesWeldedTo(body):
            X = other.body_frame().CalcPose(context, body.body_frame())
            for geometry, xyz, _ in _collisions(links.get(other.name())):
                if geometry.tag == "sphere":
                    spheres.append((X @ xyz, float(geometry.get("radius", "nan")), other.name()))
                else:
                    others.append(geometry.tag)
        if not spheres:
            kinds.update(others)
            if not spec.replace_collision and not others:
                found.append(("ERROR", "replace_collision", (
                    f"false, but the URDF gives {leg.name}'s foot link {body.name()!r} no "
                    "collision geometry: the foot cannot touch the ground")))
            elif not spec.replace_collision:
                found.append(("WARNING", "replace_collision", (
                    f"false, and {leg.name}'s foot touches the ground with the URDF's "
                    f"{others[0]}, not a sphere of foot_radius: the controllers' foot model "
                    "differs")))
            continue
        center, radius, link = min(spheres, key=lambda s: np.linalg.norm(s[0] - p_foot))
        off = float(np.linalg.norm(center - p_foot))
        if off > FOOT_TOLERANCE:
            found.append(("WARNING", f"legs.{leg.name}.foot_offset", (
                f"the URDF's collision sphere of {link!r} is at {_xyz(center)} m in "
                f"{body.name()!r}, the foot sphere's center at {_xyz(p_foot)} m "
                f"({off * 1e3:.0f} mm off)")))
        if abs(radius - spec.foot_radius) > FOOT_TOLERANCE:
            found.append(("WARNING", "foot_radius", (
                f"{spec.foot_radius:.4f} m, but the URDF's collision sphere of {leg.name}'s "
                f"foot {link!r} has radius {radius:.4f} m")))
    if not found and kinds:
        found.append(("OK", "foot_radius", (
            f"the URDF's foot collision is a {'/'.join(sorted(kinds))}, not a sphere: the "
            f"foot spheres (r {spec.foot_radius:.3f} m) at the foot frames are not compared")))
    return found


# ---------------------------------------------------------------------------------------
# The base box.


def _shape_half_extents(shape) -> np.ndarray | None:
    """A shape's half sizes along its own axes [m] (None: a mesh or another kind)."""
    if isinstance(shape, Box):
        return np.array([shape.width(), shape.depth(), shape.height()]) / 2
    if isinstance(shape, Sphere):
        return np.full(3, shape.radius())
    if isinstance(shape, Cylinder):
        return np.array([shape.radius(), shape.radius(), shape.length() / 2])
    if isinstance(shape, Capsule):
        return np.array([shape.radius(), shape.radius(), shape.length() / 2 + shape.radius()])
    if isinstance(shape, Ellipsoid):
        return np.array([shape.a(), shape.b(), shape.c()])
    return None


def _aabb(R: np.ndarray, p: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned bounds of a box (half sizes ``half``, pose R, p)."""
    extent = np.abs(R) @ half
    return p - extent, p + extent


def base_contact_boxes(added: AddedQuadruped) -> list[tuple[np.ndarray, np.ndarray]]:
    """The bounds (lower, upper corner) in the base frame of the plant's contact geometry
    on the base's links [m]."""
    plant, inspector = added.plant, added.scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    base = plant.GetBodyByName(added.model.base_body)
    boxes = []
    for body in plant.GetBodiesWeldedTo(base):
        X_BL = body.body_frame().CalcPose(context, base.body_frame())
        for gid in plant.GetCollisionGeometriesForBody(body):
            if inspector.GetProximityProperties(gid) is None:
                continue
            half = _shape_half_extents(inspector.GetShape(gid))
            if half is None:
                continue
            X = X_BL @ inspector.GetPoseInFrame(gid)
            boxes.append(_aabb(X.rotation().matrix(), X.translation(), half))
    return boxes


def _urdf_geometry_bounds(geometry: ET.Element, urdf_path: Path, meshes: bool
                          ) -> np.ndarray | None:
    """A URDF geometry element's (2, 3) bounds in its own frame, or None."""
    tag = geometry.tag
    try:
        if tag == "box":
            half = np.array([float(v) for v in geometry.get("size", "").split()]) / 2
            return np.stack([-half, half]) if half.shape == (3,) else None
        if tag == "sphere":
            r = float(geometry.get("radius"))
            return np.array([[-r] * 3, [r] * 3])
        if tag == "cylinder":
            r, h = float(geometry.get("radius")), float(geometry.get("length")) / 2
            return np.array([[-r, -r, -h], [r, r, h]])
    except (TypeError, ValueError):
        return None
    if tag != "mesh" or not meshes:
        return None
    path = _mesh_file(geometry.get("filename", ""), urdf_path)
    if path is None:
        return None
    try:
        bounds = mesh_bounds(path)
    except MeshConversionError:
        return None
    scale = _floats(geometry.get("scale")) if geometry.get("scale") else np.ones(3)
    return np.sort(bounds * scale, axis=0)


def _mesh_file(filename: str, urdf_path: Path) -> Path | None:
    """The file a URDF mesh URI names (package://example-robot-data/..., file:// or a
    relative path), or None."""
    uri = urlparse(filename)
    if uri.scheme == "package":
        if uri.netloc != "example-robot-data":
            return None
        return example_robot_data_root() / unquote(uri.path).lstrip("/")
    if uri.scheme == "file":
        return Path(unquote(uri.path))
    return urdf_path.parent / filename


def _urdf_base_bounds(spec: RobotSpec, added: AddedQuadruped, context, urdf: ET.Element,
                      meshes: bool) -> tuple[np.ndarray, np.ndarray, str] | None:
    """The bounds in the base frame of the largest collision geometry the URDF gives the
    base's links, and what it is; None when it gives none that can be measured."""
    plant = added.plant
    base = plant.GetBodyByName(spec.base_body)
    links, best, urdf_path = _urdf_links(urdf), None, resolve_urdf(spec)
    for body in plant.GetBodiesWeldedTo(base):
        X_BL = body.body_frame().CalcPose(context, base.body_frame())
        for geometry, xyz, rpy in _collisions(links.get(body.name())):
            bounds = _urdf_geometry_bounds(geometry, urdf_path, meshes)
            if bounds is None:
                continue
            center, half = bounds.mean(axis=0), (bounds[1] - bounds[0]) / 2
            R = X_BL.rotation().matrix() @ rpy_to_rotation(rpy)
            p = X_BL @ (xyz + rpy_to_rotation(rpy) @ center)
            lo, hi = _aabb(R, p, half)
            volume = float(np.prod(hi - lo))
            if best is None or volume > best[0]:
                best = (volume, lo, hi, f"the URDF's {geometry.tag} of {body.name()!r}")
    return None if best is None else best[1:]


def check_base_box(spec: RobotSpec, added: AddedQuadruped, urdf: ET.Element, boxes: list,
                   *, meshes: bool) -> Found:
    """``base_box`` against the URDF's base geometry; the base's contact geometry above the
    ground at the stance.

    Args:
        spec, added: the robot and its plant; urdf: the URDF's root element; boxes:
            :func:`base_contact_boxes`; meshes: measure a URDF collision mesh too.
    """
    height = added.model.nominal_base_height
    context = added.plant.CreateDefaultContext()  # (the base's links are rigid)
    found = []
    fld = "base_box" if spec.replace_collision else "urdf"
    if spec.replace_collision:
        ref = _urdf_base_bounds(spec, added, context, urdf, meshes)
        size, center = np.array(spec.base_box), np.array(spec.base_box_center)
        if ref is None:
            note = "base_box; the URDF gives the base no collision geometry to compare"
        else:
            lo, hi, what = ref
            ref_size, ref_center = hi - lo, (lo + hi) / 2
            ratio = np.maximum(size, 1e-9) / np.maximum(ref_size, 1e-9)
            offset = float(np.max(np.abs(center - ref_center)))
            if np.any(ratio > BOX_RATIO) or np.any(ratio < 1 / BOX_RATIO) or \
                    offset > BOX_OFFSET * float(np.max(ref_size)):
                found.append(("WARNING", "base_box", (
                    f"{_xyz(size)} m at {_xyz(center)} m, but {what} spans {_xyz(ref_size)} m "
                    f"at {_xyz(ref_center)} m (base_box_center)")))
            note = f"base_box, as {what}: {_xyz(ref_size)} m at {_xyz(ref_center)} m"
    else:
        note = "the URDF's own: replace_collision is false"
    if not boxes:
        found.append(("WARNING", fld, (
            "the base has no contact geometry: the fall monitor cannot see the body touch "
            "the ground")))
    else:
        clearance = height + min(lo[2] for lo, _ in boxes)
        if clearance <= 0:
            found.append(("ERROR", fld, (
                f"the base's contact geometry reaches {-clearance:.3f} m below the ground at "
                "the stance: the feet are not below it (the body touches the ground at once)")))
        elif clearance < CLEARANCE_WARNING:
            found.append(("WARNING", fld, (
                f"the base's contact geometry is {clearance:.3f} m above the ground at the "
                "stance: a crouch or a step puts the body on the ground")))
        elif not found:
            found.append(("OK", fld, (
                f"the base's contact geometry ({note}) is {clearance:.3f} m above the "
                "ground at the stance, the feet below it")))
    return found
