"""The robot's URDF as text: read (UTF-8, checked), what the robot YAML leaves to it (the
foot radius, the base's contact box), its effort limits, and the copy Drake's parser reads
(meshes it cannot read converted or dropped, collisions dropped, colliding material names
made unique)."""

import dataclasses
import logging
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.meshes import DrakeReadableUrdf
from drake_qmpc.robots.spec import RobotSpec, resolve_urdf
from drake_qmpc.yaml_schema import read_text_file

__all__ = [
    "HarmlessParserWarnings",
    "ReadableUrdf",
    "UrdfEffortLimits",
    "UrdfText",
    "WithUrdfGeometry",
]


class HarmlessParserWarnings(logging.Filter):
    """Drake's parser warnings that published URDFs trigger by the dozen and that change
    nothing here: joint friction (unsupported, ignored) and the inertia of near-massless
    links (frames, sensors) that fails Drake's physical-validity test."""

    _NOISE = ("non-zero value for the 'friction' attribute",
              "did not pass the test CouldBePhysicallyValid",
              "'safety_controller' found as a child of 'joint'")  # HyQ's

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        return not any(noise in message for noise in self._NOISE)


def ReadableUrdf(urdf: Path, text: str, packages: dict, *, drop_collisions: bool) -> Path:
    """The URDF (its ``text``), or a copy Drake reads: meshes converted (the meshes module)
    or dropped, collisions dropped if asked."""
    if not drop_collisions and "<mesh" not in text:
        return urdf
    readable = Path(DrakeReadableUrdf(urdf, package_paths=packages,
                                      drop_collisions=drop_collisions))
    return _UniqueMaterials(readable)


def _UniqueMaterials(urdf: Path) -> Path:
    """The URDF copy, with a visual's material that redefines a named one in another colour
    renamed (HyQ's IMU box redefines "black" with alpha 0.9: Drake's parser refuses a
    redefinition once visuals go to a SceneGraph). ``urdf`` is a copy this module wrote."""
    root = ET.fromstring(urdf.read_bytes())

    def content(material):
        return [(child.tag, sorted(child.attrib.items())) for child in material]

    defined: dict[str, list] = {}
    renamed = 0
    for material in root.iter("material"):
        name = material.get("name")
        if not name or not len(material):
            continue  # a reference to a named material
        if name not in defined:
            defined[name] = content(material)
        elif content(material) != defined[name]:
            renamed += 1
            material.set("name", f"{name}_{renamed}")
    if not renamed:
        return urdf
    target = urdf.with_name(f"{urdf.stem}-materials.urdf")
    tmp = target.with_suffix(f".{np.random.randint(1 << 30)}.tmp")
    tmp.write_bytes(ET.tostring(root, encoding="utf-8", xml_declaration=True))
    tmp.replace(target)
    return target


def UrdfText(spec: RobotSpec) -> tuple[Path, str]:
    """The robot's URDF file and its text; a ConfigError naming ``urdf`` if it is not UTF-8
    (Drake's parser reads it so, and throws from deep inside on other bytes)."""
    urdf = resolve_urdf(spec)
    try:
        return urdf, read_text_file(urdf)
    except ConfigError as err:
        raise ConfigError(f"{spec.source or spec.name}: urdf: {err}") from None


def WithUrdfGeometry(spec: RobotSpec) -> RobotSpec:
    """``spec`` with what it leaves to the URDF filled in from the URDF: the foot radius
    (``foot_radius`` 0: the collision sphere of the feet's links) and, with
    ``replace_collision``, the base's contact box (``base_box`` empty: the base link's
    collision box, and its centre).

    Raises:
        ConfigError: the URDF has no such sphere or box (naming the YAML field to give).
    """
    if spec.foot_radius > 0 and (spec.base_box or not spec.replace_collision):
        return spec
    urdf, text = UrdfText(spec)
    try:
        links = {link.get("name"): link for link in ET.fromstring(text).iter("link")}
    except ET.ParseError as err:
        raise ConfigError(f"{spec.source or spec.name}: urdf: {urdf} is not valid XML "
                          f"({err})") from None
    where = spec.source.name if spec.source is not None else spec.name
    changes = {}
    if not spec.foot_radius > 0:
        radii = {_CollisionShape(links.get(spec.legs[leg].foot_frame), "sphere", "radius")
                 for leg in LEG_NAMES}
        if len(radii) != 1 or None in radii:
            feet = ", ".join(spec.legs[leg].foot_frame for leg in LEG_NAMES)
            raise ConfigError(f"{where}: foot_radius: give the feet's contact sphere radius "
                              f"[m] (the URDF's links {feet} have no collision sphere of "
                              "one size)")
        changes["foot_radius"] = float(radii.pop()[0][0])
    if spec.replace_collision and not spec.base_box:
        box = _CollisionShape(links.get(spec.base_body), "box", "size")
        if box is None:
            raise ConfigError(f"{where}: base_box: give the base's contact box size [m] (the "
                              f"URDF's {spec.base_body!r} has no collision box)")
        changes["base_box"], changes["base_box_center"] = list(box[0]), list(box[1])
    return dataclasses.replace(spec, **changes)


def _CollisionShape(link, shape: str, attribute: str):
    """(the ``attribute`` numbers, the origin's xyz) of the first ``<collision>`` of
    ``link`` (an XML element, or None) whose geometry is a ``shape``; None if none."""
    for collision in (link.iter("collision") if link is not None else ()):
        geometry = collision.find(f"geometry/{shape}")
        if geometry is None or geometry.get(attribute) is None:
            continue
        origin = collision.find("origin")
        xyz = origin.get("xyz", "0 0 0") if origin is not None else "0 0 0"
        try:
            return (tuple(float(v) for v in geometry.get(attribute).split()),
                    tuple(float(v) for v in xyz.split()))
        except ValueError:
            return None
    return None


def UrdfEffortLimits(urdf: Path) -> dict[str, float]:
    """Joint name -> the effort of its URDF ``<limit>`` (where given)."""
    out = {}
    for joint in ET.fromstring(urdf.read_bytes()).iter("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            try:
                out[joint.get("name")] = float(limit.get("effort"))
            except ValueError:
                pass
    return out
