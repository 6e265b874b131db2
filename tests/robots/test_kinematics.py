"""Tests of drake_qmpc.robots.kinematics: the leg geometry read from each robot's plant
against the plant's own forward kinematics and Jacobians (a plain MultibodyPlant, no
SceneGraph: no meshes are read), for table1 and the real robots of example-robot-data
(skipped when that package is not installed)."""

from __future__ import annotations

import importlib.metadata
import logging
import math
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, JacobianWrtVariable

from drake_qmpc.core import leg_kinematics as lk
from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.robots.kinematics import LegGeometryFromPlant

TABLE1_URDF = pathlib.Path(__file__).parents[2] / "models" / "quadruped.urdf"
# The foot sphere's center in each calf of models/quadruped.urdf [m].
TABLE1_P_CF = (0.0, 0.0, -0.22)


def _unitree(foot: str = "foot") -> dict:
    return {leg: (f"{leg}_hip_joint", f"{leg}_thigh_joint", f"{leg}_calf_joint",
                  f"{leg}_{foot}") for leg in LEG_NAMES}


def _renamed(names: tuple[str, str, str, str], pattern: tuple[str, str, str, str]) -> dict:
    """URDF legs ``names`` (in FL, FR, RL, RR order) through ``pattern`` with {u}."""
    return {leg: tuple(p.format(u=u) for p in pattern) for leg, u in zip(LEG_NAMES, names)}


# Robot -> (URDF and SRDF under example-robot-data's share folder, base body, legs).
ROBOTS = {
    "go1": ("robots/go1_description/urdf/go1.urdf", "robots/go1_description/srdf/go1.srdf",
            "trunk", _unitree()),
    "a1": ("robots/a1_description/urdf/a1.urdf", "robots/a1_description/srdf/a1.srdf",
           "trunk", _unitree()),
    "go2": ("robots/go2_description/urdf/go2.urdf", "robots/go2_description/srdf/go2.srdf",
            "base", _unitree()),
    "solo12": ("robots/solo_description/robots/solo12.urdf",
               "robots/solo_description/srdf/solo.srdf", "base_link",
               _renamed(("FL", "FR", "HL", "HR"), ("{u}_HAA", "{u}_HFE", "{u}_KFE", "{u}_FOOT"))),
    "anymal_c": ("robots/anymal_c_simple_description/urdf/anymal.urdf",
                 "robots/anymal_c_simple_description/srdf/anymal.srdf", "base",
                 _renamed(("LF", "RF", "LH", "RH"), ("{u}_HAA", "{u}_HFE", "{u}_KFE", "{u}_FOOT"))),
    # Stretch robots.
    "b1": ("robots/b1_description/urdf/b1.urdf", "robots/b1_description/srdf/b1.srdf",
           "trunk", _unitree()),
    "laikago": ("robots/laikago_description/urdf/laikago.urdf", None, "trunk", _unitree()),
    "hyq": ("robots/hyq_description/robots/hyq_no_sensors.urdf",
            "robots/hyq_description/srdf/hyq.srdf", "trunk",
            _renamed(("lf", "rf", "lh", "rh"),
                     ("{u}_haa_joint", "{u}_hfe_joint", "{u}_kfe_joint", "{u}_foot"))),
    "anymal_b": ("robots/anymal_b_simple_description/robots/anymal.urdf",
                 "robots/anymal_b_simple_description/srdf/anymal.srdf", "base",
                 _renamed(("LF", "RF", "LH", "RH"), ("{u}_HAA", "{u}_HFE", "{u}_KFE", "{u}_FOOT"))),
}
ALL = ["table1", *ROBOTS]

# Knee directions of the standing poses (SRDF "standing"): knee backward on Unitree robots
# and the front legs of the others, forward on the hind legs of Solo12, ANYmal and HyQ.
B, F = lk.KNEE_BACKWARD, lk.KNEE_FORWARD
KNEES = {name: (B, B, B, B) for name in ("table1", "go1", "a1", "go2", "b1", "laikago")}
KNEES.update({name: (B, B, F, F) for name in ("solo12", "anymal_c", "anymal_b", "hyq")})


def _share() -> pathlib.Path | None:
    """example-robot-data's share folder (package ``example-robot-data``), or None."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    for f in dist.files or ():
        if str(f).endswith("share/example-robot-data/robots/go1_description/urdf/go1.urdf"):
            return pathlib.Path(dist.locate_file(f)).parents[3]
    return None


class Robot:
    """A robot's plant (finalized), a context at its SRDF standing pose, the names."""

    def __init__(self, name: str):
        self.name = name
        self.plant = MultibodyPlant(0.0)
        self.q_standing: dict[str, float] = {}
        if name == "table1":
            Parser(self.plant).AddModels(str(TABLE1_URDF))
            for leg in LEG_NAMES:
                self.plant.AddFrame(FixedOffsetFrame(
                    f"{leg}_foot", self.plant.GetFrameByName(f"{leg}_calf"),
                    RigidTransform(TABLE1_P_CF)))
            self.base = "base"
            self.legs = {leg: (f"{leg}_hip_abad", f"{leg}_hip_pitch", f"{leg}_knee",
                               f"{leg}_foot") for leg in LEG_NAMES}
            self.q_standing = dict(zip(
                [n for leg in LEG_NAMES for n in self.legs[leg][:3]],
                lk.nominal_joint_positions().tolist()))
        else:
            share = _share()
            if share is None:
                pytest.skip("example-robot-data is not installed: pip install -e '.[robots]'")
            urdf, srdf, self.base, self.legs = ROBOTS[name]
            parser = Parser(self.plant)
            parser.package_map().Add("example-robot-data", str(share))
            drake_logger = logging.getLogger("drake")
            level = drake_logger.level
            drake_logger.setLevel(logging.ERROR)  # the URDFs' inertia warnings
            try:
                parser.AddModels(str(share / urdf))
            finally:
                drake_logger.setLevel(level)
            if srdf is not None:
                root = ET.parse(share / srdf).getroot()
                (state,) = [s for s in root.iter("group_state") if s.get("name") == "standing"]
                self.q_standing = {j.get("name"): float(j.get("value"))
                                   for j in state.iter("joint") if j.get("name") != "root_joint"}
        self.plant.Finalize()
        self.context = self.plant.CreateDefaultContext()
        for joint_name, q in self.q_standing.items():
            self.plant.GetJointByName(joint_name).set_angle(self.context, q)
        self.geom = LegGeometryFromPlant(self.plant, self.context, base_body=self.base,
                                         legs=self.legs, foot_radius=0.02)
        self.frame_B = self.plant.GetBodyByName(self.base).body_frame()
        self.joints = [self.plant.GetJointByName(n) for leg in LEG_NAMES
                       for n in self.legs[leg][:3]]
        self.feet = [self.plant.GetFrameByName(self.legs[leg][3]) for leg in LEG_NAMES]

    def set_q(self, q12, rng: np.random.Generator | None = None) -> None:
        """Leg angles q12, and a random base pose if rng (the results are in B)."""
        for index in self.plant.GetFloatingBaseBodies() if rng is not None else ():
            self.plant.SetFreeBodyPose(
                self.context, self.plant.get_body(index),
                RigidTransform(RollPitchYaw(rng.uniform(-0.5, 0.5, 3)), rng.uniform(-1, 1, 3)))
        for joint, q in zip(self.joints, q12):
            joint.set_angle(self.context, q)

    def random_q(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, 12) angles within the limits and within a turn of their middle [rad]."""
        lo, hi = self.geom.q_lower_all, self.geom.q_upper_all
        mid = 0.5 * (lo + hi)
        return rng.uniform(np.maximum(lo, mid - math.pi), np.minimum(hi, mid + math.pi),
                           size=(n, 12))

    def standing_q(self) -> np.ndarray | None:
        """(12,) the SRDF standing pose in leg order, or None without one."""
        if not self.q_standing:
            return None
        return np.array([self.q_standing[j.name()] for j in self.joints])


_CACHE: dict[str, Robot] = {}


@pytest.fixture(params=ALL)
def robot(request) -> Robot:
    if request.param not in _CACHE:
        _CACHE[request.param] = Robot(request.param)
    return _CACHE[request.param]


def _on_ik_branch(q_leg, geom: lk.LegGeometry, i: int, margin: float = 1e-2) -> bool:
    """True if q_leg is the solution leg_ik picks (see leg_ik): the foot below the ab/ad
    axis in the leg's plane, the knee bent to its side, hip and knee within a turn of
    their limits' middle."""
    s0, _, s2 = geom.axis_signs[i]
    c, s = math.cos(s0 * q_leg[0]), math.sin(s0 * q_leg[0])
    r = np.array(lk.foot_positions(np.tile(q_leg, 4), geom)[i]) - geom.hip_positions[i]
    depth = -s * r[1] + c * r[2]  # z of Rx(-s0 q0) r
    (dkx, _, dkz), (dfx, _, dfz) = geom.knee_offsets[i], geom.foot_offsets[i]
    bend = s2 * q_leg[2] - (math.atan2(dkx, dkz) - math.atan2(dfx, dfz))
    bend = (bend + math.pi) % (2 * math.pi) - math.pi
    lo, hi = np.array(geom.q_lower[i]), np.array(geom.q_upper[i])
    mid = 0.5 * (lo + hi)
    in_window = all(max(lo[j], mid[j] - math.pi) <= q_leg[j] < min(hi[j], mid[j] + math.pi)
                    for j in (1, 2))
    return (depth < -margin and margin < geom.knee_directions[i] * bend < math.pi - margin
            and in_window)


def test_fk_matches_the_plant(robot: Robot):
    rng = np.random.default_rng(1)
    err = 0.0
    for q12 in robot.random_q(rng, 30):
        robot.set_q(q12, rng)
        p = lk.foot_positions(q12, robot.geom)
        for i, foot in enumerate(robot.feet):
            p_plant = foot.CalcPose(robot.context, robot.frame_B).translation()
            err = max(err, float(np.max(np.abs(p[i] - p_plant))))
    assert err < 1e-9, err


def test_jacobian_matches_the_plant(robot: Robot):
    rng = np.random.default_rng(2)
    v_idx = np.array([j.velocity_start() for j in robot.joints])
    err = 0.0
    for q12 in robot.random_q(rng, 20):
        robot.set_q(q12, rng)
        _, jacobians = lk.foot_positions_and_jacobians(q12, robot.geom)
        for i, foot in enumerate(robot.feet):
            J_full = robot.plant.CalcJacobianTranslationalVelocity(
                robot.context, JacobianWrtVariable.kV, foot, np.zeros(3), robot.frame_B,
                robot.frame_B)
            J = np.array(jacobians[i]).reshape(3, 3)
            err = max(err, float(np.max(np.abs(J - J_full[:, v_idx[3 * i : 3 * i + 3]]))))
            others = np.delete(v_idx, np.arange(3 * i, 3 * i + 3))
            np.testing.assert_allclose(J_full[:, others], 0.0, atol=1e-15)
    assert err < 1e-9, err


def test_ik_inverts_fk_on_the_knee_branch(robot: Robot):
    rng = np.random.default_rng(3)
    geom = robot.geom
    n_same, err = 0, 0.0
    for q12 in robot.random_q(rng, 150):
        p = lk.foot_positions(q12, geom)
        q_ik = np.array(lk.leg_ik(p, geom=geom)[0])
        assert np.all(q_ik >= geom.q_lower_all) and np.all(q_ik <= geom.q_upper_all)
        for i in range(4):
            if _on_ik_branch(q12[3 * i : 3 * i + 3], geom, i):
                err = max(err, float(np.max(np.abs(q_ik[3 * i : 3 * i + 3]
                                                   - q12[3 * i : 3 * i + 3]))))
                n_same += 1
    assert n_same > 60, n_same  # of 600 legs: the branch test is exercised
    assert err < 1e-8, err


def test_ik_of_any_target_is_finite_within_limits(robot: Robot):
    rng = np.random.default_rng(4)
    geom = robot.geom
    hips = np.array(geom.hip_positions)
    targets = [hips + rng.normal(scale=scale, size=(4, 3)) for scale in (0.01, 0.3, 3.0)
               for _ in range(30)]
    targets += [hips, np.full((4, 3), 1e300), np.tile([1e-300, -1e300, 1e300], (4, 1))]
    for p in targets:
        q, qd = lk.leg_ik(p, rng.normal(size=(4, 3)), geom=geom)
        assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd)), p
        assert np.all(q >= geom.q_lower_all) and np.all(q <= geom.q_upper_all), p


def test_ik_picks_the_standing_pose(robot: Robot):
    q = robot.standing_q()
    if q is None:
        pytest.skip(f"{robot.name} has no standing pose (no SRDF)")
    assert robot.geom.knee_directions == KNEES[robot.name]
    q_ik = np.array(lk.leg_ik(lk.foot_positions(q, robot.geom), geom=robot.geom)[0])
    np.testing.assert_allclose(q_ik, q, atol=1e-8)


def test_knee_direction_at_the_zero_configuration(robot: Robot):
    # The rule without a standing pose: the joint limits (Unitree, HyQ), else the bend at
    # the zero configuration (ANYmal's curved shanks); Solo12's straight legs cannot tell.
    context = robot.plant.CreateDefaultContext()
    kwargs = {"base_body": robot.base, "legs": robot.legs, "foot_radius": 0.02}
    if robot.name == "solo12":
        with pytest.raises(ValueError, match="leg FL: cannot tell the knee direction of 'FL_KFE'"):
            LegGeometryFromPlant(robot.plant, context, **kwargs)
        geom = LegGeometryFromPlant(robot.plant, context, knee_directions=KNEES["solo12"],
                                    **kwargs)
    else:
        geom = LegGeometryFromPlant(robot.plant, context, **kwargs)
    assert geom == robot.geom
    assert robot.plant.GetPositions(robot.context).any()  # the caller's context untouched


def test_table1_is_the_default_geometry():
    assert Robot("table1").geom == lk.DEFAULT_GEOMETRY


# --- Bad input ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def table1() -> Robot:
    return Robot("table1")


def _build(table1: Robot, legs=None, **kwargs):
    args = {"base_body": "base", "legs": legs or table1.legs, "foot_radius": 0.02}
    args.update(kwargs)
    return LegGeometryFromPlant(table1.plant, table1.context, **args)


def _with(table1: Robot, leg: str, names) -> dict:
    legs = dict(table1.legs)
    legs[leg] = names
    return legs


def test_unknown_names_raise_value_error(table1):
    with pytest.raises(ValueError, match="leg RL: the plant has no hip joint 'RL_hip'"):
        _build(table1, _with(table1, "RL", ("RL_hip_abad", "RL_hip", "RL_knee", "RL_foot")))
    with pytest.raises(ValueError, match="leg FR: the plant has no foot frame 'FR_toe'"):
        _build(table1, _with(table1, "FR", ("FR_hip_abad", "FR_hip_pitch", "FR_knee", "FR_toe")))
    with pytest.raises(ValueError, match="no body 'trunk'"):
        _build(table1, base_body="trunk")
    with pytest.raises(ValueError, match="legs must name the legs FL, FR, RL, RR"):
        _build(table1, {k: v for k, v in table1.legs.items() if k != "RR"})


def test_wrong_structure_raises_value_error(table1):
    with pytest.raises(ValueError, match=r"leg FL, ab/ad joint 'FL_hip_pitch': axis \[0.0, 1.0, "
                                         r"0.0\].*not an ab/ad-hip-knee leg"):
        _build(table1, _with(table1, "FL", ("FL_hip_pitch", "FL_hip_abad", "FL_knee", "FL_foot")))
    with pytest.raises(ValueError, match="leg RR: joints .* are not a chain .* not an "
                                         "ab/ad-hip-knee leg"):
        _build(table1, _with(table1, "RR", ("RR_hip_abad", "RR_knee", "RR_hip_pitch", "RR_foot")))
    with pytest.raises(ValueError, match="leg FR: joints .* are not a chain"):
        _build(table1, _with(table1, "FR", ("FR_hip_abad", "FR_hip_pitch", "FR_knee", "FL_foot")))


def test_knee_directions_given(table1):
    geom = _build(table1, knee_directions={"RL": lk.KNEE_FORWARD})
    assert geom.knee_directions == (B, B, F, B)
    assert _build(table1, knee_directions=(F, F, B, B)).knee_directions == (F, F, B, B)
    with pytest.raises(ValueError, match=r"knee_directions\['FL'\] must be KNEE_BACKWARD"):
        _build(table1, knee_directions={"FL": 0})
    with pytest.raises(ValueError, match="knee_directions names unknown legs"):
        _build(table1, knee_directions={"LF": -1})
