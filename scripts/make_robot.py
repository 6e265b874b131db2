"""Write a quadruped that is not shipped: a URDF and a minimal robot YAML (no ``defaults``).

The robot of docs/robots.md's guide, "Add your robot in 10 minutes": by default a 20 kg
body 0.75 m long with its hips 0.10 m below it, 0.30 m thighs and shanks, 1 kg legs,
front knees backward and rear knees forward (an X, as HyQ's), standing at 0.505 m. Every
number is an option, so that tests can make robots that are wrong in one way::

    python scripts/make_robot.py --out /tmp/longleg
    qmpc robot check /tmp/longleg/longleg.yaml
    qmpc run gait_trot --robot /tmp/longleg/longleg.yaml

The URDF carries what a published one does: links with masses and inertias, revolute
joints with limits and effort, transmissions with the rotor inertia and gear ratio
(Drake's ``drake:rotor_inertia``, ``drake:gear_ratio``), a collision box on the base and a
collision sphere at each foot (the robot YAML reads both).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

LEGS = {"FL": (1, 1), "FR": (1, -1), "RL": (-1, 1), "RR": (-1, -1)}


def _box_inertia(m: float, x: float, y: float, z: float) -> str:
    ixx, iyy, izz = (m * (b * b + c * c) / 12.0 for b, c in ((y, z), (x, z), (x, y)))
    return f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'


def _rod_inertia(m: float, length: float, radius: float) -> str:
    ixx = m * (3 * radius ** 2 + length ** 2) / 12.0
    izz = m * radius ** 2 / 2.0
    return f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{ixx:.6g}" iyz="0" izz="{izz:.6g}"/>'


def _link(name: str, mass: float, com: str, inertia: str, visual: str = "") -> str:
    return (f'  <link name="{name}">\n    <inertial><origin xyz="{com}"/><mass value="{mass:.6g}"/>'
            f'{inertia}</inertial>\n{visual}  </link>\n')


def _joint(name, parent, child, xyz, axis, lower, upper, effort) -> str:
    return (f'  <joint name="{name}" type="revolute">\n    <parent link="{parent}"/>'
            f'<child link="{child}"/>\n    <origin xyz="{xyz}"/><axis xyz="{axis}"/>\n'
            f'    <limit lower="{lower:.4g}" upper="{upper:.4g}" effort="{effort:.4g}" '
            f'velocity="30"/>\n  </joint>\n')


def _transmission(joint: str, rotor: float, ratio: float) -> str:
    return (f'  <transmission name="{joint}_tr"><type>transmission_interface/SimpleTransmission'
            f'</type>\n    <joint name="{joint}"><hardwareInterface>EffortJointInterface'
            f'</hardwareInterface></joint>\n    <actuator name="{joint}_motor">'
            f'<drake:rotor_inertia value="{rotor:.4g}"/><drake:gear_ratio value="{ratio:.4g}"/>'
            f'</actuator>\n  </transmission>\n')


def make_urdf(a: argparse.Namespace) -> str:
    """The URDF text of the robot the options describe."""
    L, W, H = a.body_length, a.body_width, a.body_height
    parts = ['<?xml version="1.0"?>\n<robot name="%s" xmlns:drake="http://drake.mit.edu">\n'
             % a.name]
    visual = (f'    <visual><geometry><box size="{L} {W} {H}"/></geometry></visual>\n'
              f'    <collision><geometry><box size="{L} {W} {H}"/></geometry></collision>\n')
    parts.append(_link("base", a.body_mass, "0 0 0", _box_inertia(a.body_mass, L, W, H),
                       visual))
    m_hip, m_thigh, m_shank = (a.leg_mass * f for f in (0.3, 0.4, 0.3))
    hip_x, hip_y = a.hip_x if a.hip_x is not None else 0.4 * L, 0.4 * W
    r = 0.025  # the links' radius [m]
    for leg, (sx, sy) in LEGS.items():
        front = sx > 0
        backward = (a.knees == "backward") or (a.knees == "x" and front)
        knee_lo, knee_hi = (-2.7, -0.4) if backward else (0.4, 2.7)
        if a.wrong_knee_limits:
            knee_lo, knee_hi = -knee_hi, -knee_lo
        rod = (f'    <visual><origin xyz="0 0 {-a.leg / 2}"/><geometry><cylinder radius="{r}" '
               f'length="{a.leg}"/></geometry></visual>\n')
        parts.append(_link(f"{leg}_hip", m_hip, "0 0 0", _box_inertia(m_hip, 0.08, 0.08, 0.08)))
        parts.append(_link(f"{leg}_thigh", m_thigh, f"0 0 {-a.leg / 2}",
                           _rod_inertia(m_thigh, a.leg, r), rod))
        parts.append(_link(f"{leg}_shank", m_shank, f"0 0 {-a.leg / 2}",
                           _rod_inertia(m_shank, a.leg, r), rod))
        foot = (f'    <visual><geometry><sphere radius="{a.foot_radius}"/></geometry></visual>\n'
                f'    <collision><geometry><sphere radius="{a.foot_radius}"/></geometry>'
                f'</collision>\n')
        parts.append(_link(f"{leg}_foot", 0.01, "0 0 0", _box_inertia(0.01, 0.02, 0.02, 0.02),
                           foot))
        parts.append(_joint(f"{leg}_abad", "base", f"{leg}_hip",
                            f"{sx * hip_x:.4g} {sy * hip_y:.4g} {-a.hip_drop:.4g}", "1 0 0",
                            -0.8, 0.8, a.effort))
        parts.append(_joint(f"{leg}_hip", f"{leg}_hip", f"{leg}_thigh",
                            f"0 {sy * a.hip_offset:.4g} 0", "0 1 0", -2.6, 2.6, a.effort))
        parts.append(_joint(f"{leg}_knee", f"{leg}_thigh", f"{leg}_shank",
                            f"0 0 {-a.leg:.4g}", "0 1 0", knee_lo, knee_hi, a.effort))
        parts.append(f'  <joint name="{leg}_foot_fixed" type="fixed"><parent link="{leg}_shank"/>'
                     f'<child link="{leg}_foot"/><origin xyz="0 0 {-a.leg:.4g}"/></joint>\n')
        for j in ("abad", "hip", "knee"):
            parts.append(_transmission(f"{leg}_{j}", a.rotor_inertia, a.gear_ratio))
    parts.append("</robot>\n")
    return "".join(parts)


def make_yaml(a: argparse.Namespace, urdf_name: str) -> str:
    """The minimal robot YAML: the URDF, the base, the legs and the stance; no defaults."""
    depth = a.stance_height - a.foot_radius - a.hip_drop
    legs = []
    for leg, (sx, _) in LEGS.items():
        backward = (a.knees == "backward") or (a.knees == "x" and sx > 0)
        legs.append(f"  {leg}: {{joints: [{leg}_abad, {leg}_hip, {leg}_knee], "
                    f"foot_frame: {leg}_foot, knee: {'backward' if backward else 'forward'}}}")
    return "\n".join([
        f"# Written by scripts/make_robot.py: {' '.join(sys.argv[1:]) or '(defaults)'}",
        f"name: {a.name}",
        f'description: "A robot made by scripts/make_robot.py ({a.body_mass:g} kg body, '
        f'{a.leg:g} m thighs and shanks)."',
        f"urdf: {urdf_name}",
        "base_body: base",
        "legs:", *legs,
        "# The feet straight below the hip joints, this deep [m].",
        f"stance: {{hip_to_foot: {a.hip_to_foot if a.hip_to_foot else round(depth, 4)}}}",
        ""])


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True, help="folder to write NAME.urdf and NAME.yaml to")
    p.add_argument("--name", default="longleg")
    p.add_argument("--body-mass", type=float, default=20.0, help="[kg]")
    p.add_argument("--body-length", type=float, default=0.75, help="[m]")
    p.add_argument("--body-width", type=float, default=0.30, help="[m]")
    p.add_argument("--body-height", type=float, default=0.12, help="[m]")
    p.add_argument("--hip-x", type=float, default=None, help="hips' distance ahead/behind [m]")
    p.add_argument("--hip-drop", type=float, default=0.10, help="hips below the base [m]")
    p.add_argument("--hip-offset", type=float, default=0.06, help="ab/ad to hip, sideways [m]")
    p.add_argument("--leg", type=float, default=0.30, help="thigh and shank length [m]")
    p.add_argument("--leg-mass", type=float, default=1.0, help="each leg [kg]")
    p.add_argument("--foot-radius", type=float, default=0.025, help="[m]")
    p.add_argument("--knees", choices=("x", "backward", "forward"), default="x",
                   help="x: front backward, rear forward (default)")
    p.add_argument("--wrong-knee-limits", action="store_true",
                   help="knee limits of the other direction (a robot to check)")
    p.add_argument("--effort", type=float, default=80.0, help="every joint's limit [N m]")
    p.add_argument("--rotor-inertia", type=float, default=1e-4, help="[kg m^2]")
    p.add_argument("--gear-ratio", type=float, default=9.0)
    p.add_argument("--stance-height", type=float, default=0.505, help="base height [m]")
    p.add_argument("--hip-to-foot", type=float, default=0.0,
                   help="stance depth [m] (overrides --stance-height)")
    a = p.parse_args(argv)
    if not (a.leg > 0 and a.body_mass > 0 and a.leg_mass > 0):
        p.error("--leg, --body-mass and --leg-mass must be > 0")
    if not a.hip_to_foot and not 0 < a.stance_height - a.foot_radius - a.hip_drop < 2 * a.leg:
        p.error("--stance-height: the feet cannot reach the ground at this height")
    return a


def main(argv=None) -> int:
    a = parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    urdf = out / f"{a.name}.urdf"
    urdf.write_text(make_urdf(a))
    robot = out / f"{a.name}.yaml"
    robot.write_text(make_yaml(a, urdf.name))
    print(f"wrote {robot} and {urdf} ({a.body_mass + 4 * a.leg_mass:g} kg, legs "
          f"{2 * a.leg:g} m long)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
