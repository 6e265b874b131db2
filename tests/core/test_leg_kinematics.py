"""Tests of drake_qmpc.core.leg_kinematics: closed forms, finite differences, and the Drake
plant built from models/quadruped.urdf (a MultibodyPlant only, no Simulator)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydrake.geometry import Role, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.core import leg_kinematics as lk
from drake_qmpc.core.layout import JOINT_NAMES
from tests.table1 import CALF_BODIES, P_CF_C, AddTable1

GEOM = lk.DEFAULT_GEOMETRY
LO, HI = np.array(GEOM.q_lower[0]), np.array(GEOM.q_upper[0])  # the legs share them


@pytest.fixture(scope="module")
def drake_plant():
    builder = DiagramBuilder()
    plant = AddTable1(builder).plant
    diagram = builder.Build()
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    return plant, context


def _random_q_legs(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 12) joint angles uniformly within the limits [rad]."""
    return rng.uniform(GEOM.q_lower_all, GEOM.q_upper_all, size=(n, 12))


def _set_state(plant, context, q12, X_WB):
    plant.SetFreeBodyPose(context, plant.GetBodyByName("base"), X_WB)
    q = plant.GetPositions(context)
    q[np.arange(7, 19)] = q12  # table1's joints in leg order (tests/robots/test_table1.py)
    plant.SetPositions(context, q)


def _leg_q(q_leg, i: int) -> np.ndarray:
    """(12,) angles with leg i at q_leg and the other legs at the nominal stance."""
    q = lk.nominal_joint_positions()
    q[3 * i : 3 * i + 3] = q_leg
    return q


def fk(q12) -> np.ndarray:
    """lk.foot_positions as a (4, 3) array [m]."""
    return np.array(lk.foot_positions(q12))


def fk_jac(q12) -> tuple[np.ndarray, np.ndarray]:
    """lk.foot_positions_and_jacobians as (4, 3) and (4, 3, 3) arrays."""
    p, J = lk.foot_positions_and_jacobians(q12)
    return np.array(p), np.array(J).reshape(4, 3, 3)


def ik(p_feet, v_feet=None, **kwargs):
    """lk.leg_ik as (12,) arrays (qd None without v_feet)."""
    q, qd = lk.leg_ik(p_feet, v_feet, **kwargs)
    return np.array(q), (None if qd is None else np.array(qd))


def _foot(q_leg, i: int) -> np.ndarray:
    """Foot i's center for leg i at q_leg, (3,) [m]."""
    return fk(_leg_q(q_leg, i))[i]


def _ik_leg(target, i: int) -> np.ndarray:
    """Leg i's angles reaching ``target`` (the other feet at their nominal points), (3,)."""
    p = lk.nominal_foot_positions_base()
    p[i] = target
    return ik(p)[0][3 * i : 3 * i + 3]


def _foot_below_hip(q_leg: np.ndarray) -> bool:
    """True if the foot is below the hip-pitch joint in the leg plane (IK's main branch)."""
    _, q1, q2 = q_leg
    return -GEOM.l_thigh * np.cos(q1) - GEOM.l_calf * np.cos(q1 + q2) < -1e-3


# --- Closed forms --------------------------------------------------------------------------


def test_leg_order():
    assert lk.LEG_NAMES == ("FL", "FR", "RL", "RR")


def test_zero_angles_point_straight_down():
    expected = GEOM.p_BH + np.column_stack(
        [np.zeros(4), GEOM.abad_to_hip, np.full(4, -GEOM.l_thigh - GEOM.l_calf)])
    np.testing.assert_allclose(fk(np.zeros(12)), expected, atol=1e-15)
    np.testing.assert_allclose(fk([0.0] * 12), expected, atol=1e-15)  # a list
    # Plain floats out (the 500 Hz callers compute on them).
    p, J = lk.foot_positions_and_jacobians(np.zeros(12))
    assert all(type(a) is float for row in p + J for a in row)
    assert len(p) == 4 and len(J) == 4 and all(len(j) == 9 for j in J)


def test_positive_hip_pitch_moves_foot_backward():
    FL = 0
    p0 = _foot([0.0, 0.0, 0.0], FL)
    p1 = _foot([0.0, 0.3, 0.0], FL)
    assert p1[0] < p0[0] - 0.1
    # Positive abad (about +x) swings a hanging foot toward +y.
    assert _foot([0.3, 0.0, 0.0], FL)[1] > p0[1] + 0.1


def test_nominal_stance_closed_form():
    q = lk.nominal_joint_positions()
    # Equal links, foot straight below at depth 0.28: hip = acos(0.28 / 0.44), knee = -2 hip.
    a = np.arccos(0.28 / 0.44)
    np.testing.assert_allclose(q, np.tile([0.0, a, -2.0 * a], 4), atol=1e-12)
    assert np.all(q >= GEOM.q_lower_all) and np.all(q <= GEOM.q_upper_all)
    p = fk(q)
    np.testing.assert_allclose(p[:, 0], [0.19, 0.19, -0.19, -0.19], atol=1e-12)
    np.testing.assert_allclose(p[:, 1], [0.15, -0.15, 0.15, -0.15], atol=1e-12)
    np.testing.assert_allclose(p[:, 2], -0.28, atol=1e-12)
    assert lk.NOMINAL_BASE_HEIGHT == pytest.approx(lk.NOMINAL_HIP_TO_FOOT + GEOM.foot_radius)


# --- Against Drake -------------------------------------------------------------------------


def test_geometry_defaults_equal_urdf(drake_plant):
    plant, _ = drake_plant
    for k, name in enumerate(JOINT_NAMES):
        joint = plant.GetJointByName(name)
        assert joint.position_lower_limits()[0] == pytest.approx(LO[k % 3])
        assert joint.position_upper_limits()[0] == pytest.approx(HI[k % 3])
    assert AddTable1().model.foot_radius == GEOM.foot_radius


def test_foot_sphere_radius_in_scene_graph():
    builder = DiagramBuilder()
    plant, scene_graph, _, _ = AddTable1(builder)
    inspector = scene_graph.model_inspector()
    for body_name in CALF_BODIES:
        (gid,) = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(body_name))
        shape = inspector.GetShape(gid)
        assert isinstance(shape, Sphere)
        assert shape.radius() == pytest.approx(GEOM.foot_radius)
        X_CG = inspector.GetPoseInFrame(gid)
        np.testing.assert_allclose(X_CG.translation(), P_CF_C, atol=1e-15)
        assert inspector.GetProperties(gid, Role.kProximity) is not None


def test_fk_matches_drake_at_random_configurations(drake_plant):
    plant, context = drake_plant
    rng = np.random.default_rng(1)
    for q12 in _random_q_legs(rng, 40):
        X_WB = RigidTransform(RollPitchYaw(rng.uniform(-0.5, 0.5, 3)), rng.uniform(-1, 1, 3))
        _set_state(plant, context, q12, X_WB)
        p_WF_drake = np.stack([plant.CalcPointsPositions(
            context, plant.GetFrameByName(n), P_CF_C, plant.world_frame())[:, 0]
            for n in CALF_BODIES])
        p_BF_drake = np.stack([X_WB.inverse().multiply(p) for p in p_WF_drake])
        np.testing.assert_allclose(fk(q12), p_BF_drake, atol=1e-12)
        # Also through CalcPointsPositions, expressed directly in the base frame; and the
        # positions of foot_positions_and_jacobians are the same numbers.
        positions, _ = fk_jac(q12)
        np.testing.assert_array_equal(positions, fk(q12))
        base_frame = plant.GetFrameByName("base")
        for i, body_name in enumerate(CALF_BODIES):
            p = plant.CalcPointsPositions(
                context, plant.GetFrameByName(body_name), P_CF_C, base_frame
            )
            np.testing.assert_allclose(positions[i], p[:, 0], atol=1e-12)


def test_jacobian_matches_drake(drake_plant):
    plant, context = drake_plant
    rng = np.random.default_rng(2)
    base_frame = plant.GetFrameByName("base")
    v_idx = np.arange(6, 18)  # table1's joint rates in leg order
    for q12 in _random_q_legs(rng, 20):
        X_WB = RigidTransform(RollPitchYaw(rng.uniform(-0.5, 0.5, 3)), rng.uniform(-1, 1, 3))
        _set_state(plant, context, q12, X_WB)
        _, jacobians = fk_jac(q12)
        for i, body_name in enumerate(CALF_BODIES):
            J_full = plant.CalcJacobianTranslationalVelocity(
                context,
                JacobianWrtVariable.kV,
                plant.GetFrameByName(body_name),
                P_CF_C,
                base_frame,
                base_frame,
            )
            J_drake = J_full[:, v_idx[3 * i : 3 * i + 3]]
            np.testing.assert_allclose(jacobians[i], J_drake, atol=1e-12)
            # The other legs' joints do not move this foot.
            others = np.delete(v_idx, np.arange(3 * i, 3 * i + 3))
            np.testing.assert_allclose(J_full[:, others], 0.0, atol=1e-15)


# --- Jacobian ------------------------------------------------------------------------------


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(3)
    h = 1e-6
    for q12 in _random_q_legs(rng, 25):
        _, J = fk_jac(q12)
        # Column j of every leg's Jacobian: moving joint j of all legs at once.
        for j, e in enumerate(np.eye(3)):
            dq = h * np.tile(e, 4)
            dp = (fk(q12 + dq) - fk(q12 - dq)) / (2 * h)
            np.testing.assert_allclose(J[:, :, j], dp, atol=1e-9)


# --- Inverse kinematics --------------------------------------------------------------------


def test_ik_round_trip_at_random_reachable_targets():
    rng = np.random.default_rng(5)
    n_same_q = 0
    for q12 in _random_q_legs(rng, 500):
        p = fk(q12)
        q_ik, qd = ik(p)
        assert qd is None
        np.testing.assert_allclose(fk(q_ik), p, atol=1e-10)
        assert np.all(q_ik >= GEOM.q_lower_all) and np.all(q_ik <= GEOM.q_upper_all)
        for i in range(4):
            q_leg = q12[3 * i : 3 * i + 3]
            if _foot_below_hip(q_leg):
                # The knee-backward, foot-below-hip solution is unique within the limits.
                np.testing.assert_allclose(q_ik[3 * i : 3 * i + 3], q_leg, atol=1e-7)
                n_same_q += 1
    assert n_same_q > 500  # most of the 2000 legs, so the branch check is exercised


def test_ik_far_target_gives_fully_extended_leg_toward_it():
    for i in range(4):
        hip_pitch = GEOM.p_BH[i] + [0.0, GEOM.abad_to_hip[i], 0.0]
        q = _ik_leg(hip_pitch + [0.0, 0.0, -1.0], i)
        assert q[2] == pytest.approx(HI[2])  # knee at its straightest
        p = _foot(q, i)
        reach = 2 * GEOM.l_thigh * np.cos(HI[2] / 2)  # equal links
        np.testing.assert_allclose(p, hip_pitch + [0.0, 0.0, -reach], atol=1e-12)


@pytest.mark.parametrize(
    "target",
    [
        [5.0, 3.0, -4.0],  # far away
        [0.0, 0.0, 10.0],  # far above
        [0.19, 0.07, 0.0],  # at the abad axis (inside the hip offset)
        [0.19, 0.15, 0.0],  # at the hip-pitch joint
        [0.19, 0.15, -0.01],  # too close to fold the knee that far
        [0.19, 0.9, -0.1],  # far to the side: abad limit
        [1e-300, -1e300, 1e300],  # absurd magnitudes
    ],
)
def test_ik_unreachable_targets_give_finite_angles_within_limits(target):
    q = ik(np.tile(target, (4, 1)))[0]
    assert np.all(np.isfinite(q)), q
    assert np.all(q >= GEOM.q_lower_all) and np.all(q <= GEOM.q_upper_all), q


def test_ik_clips_toward_target_not_arbitrarily():
    # Beyond reach in front and below: the foot should end near the straight-line limit.
    target = np.array([0.19 + 0.3, 0.15, -0.4])
    q = _ik_leg(target, 0)
    p = _foot(q, 0)
    hip_pitch = np.array([0.19, 0.15, 0.0])
    direction = (target - hip_pitch) / np.linalg.norm(target - hip_pitch)
    np.testing.assert_allclose(
        (p - hip_pitch) / np.linalg.norm(p - hip_pitch), direction, atol=1e-12
    )


def test_ik_rates_are_damped_least_squares():
    rng = np.random.default_rng(6)
    damping = 1e-3
    for q12 in _random_q_legs(rng, 20):
        p = fk(q12)
        v = rng.normal(size=(4, 3))
        q_ik, qd = ik(p, v, damping=damping)
        np.testing.assert_array_equal(q_ik, ik(p)[0])
        _, J_ik = fk_jac(q_ik)
        for i in range(4):
            expected = np.linalg.solve(J_ik[i].T @ J_ik[i] + damping * np.eye(3), J_ik[i].T @ v[i])
            np.testing.assert_allclose(qd[3 * i : 3 * i + 3], expected, rtol=1e-9, atol=1e-12)
    # Lists in, the same numbers out.
    q_list, qd_list = ik(p.tolist(), v.tolist(), damping=damping)
    np.testing.assert_array_equal(q_list, q_ik)
    np.testing.assert_array_equal(qd_list, qd)


def test_ik_rates_stay_bounded_at_the_stretched_leg():
    # Straight down at full reach: J loses rank (no vertical motion), qd stays finite.
    p = lk.hip_pitch_positions_base()
    p[:, 2] -= GEOM.l_thigh + GEOM.l_calf
    _, qd = ik(p, np.tile([0.0, 0.0, 1.0], (4, 1)))
    assert np.all(np.isfinite(qd)) and np.abs(qd).max() < 1e3


def test_bad_arguments_raise_value_error():
    with pytest.raises(ValueError, match="q12"):
        lk.foot_positions(np.zeros(11))
    with pytest.raises(ValueError, match="q12"):
        lk.foot_positions_and_jacobians([0.0] * 13)
    for bad in (np.zeros((3, 3)), np.zeros((4, 2)), np.zeros(12), [[0.0, 0.0]] * 4, 1.0):
        with pytest.raises(ValueError, match=r"p_feet and v_feet must have shape \(4, 3\)"):
            lk.leg_ik(bad)
    with pytest.raises(ValueError, match="v_feet"):
        lk.leg_ik(np.zeros((4, 3)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="damping"):
        lk.leg_ik(np.zeros((4, 3)), np.zeros((4, 3)), damping=0.0)


def test_core_does_not_import_pydrake():
    import ast
    import pathlib

    source = pathlib.Path(lk.__file__).read_text()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module]
            assert not any(n and n.startswith("pydrake") for n in names)


# --- The default robot: the same numbers as the fixed-geometry formulas -------------------


def _in_plane_fk_jac(q0, q1, q2, i):
    """The earlier closed forms of the default robot's legs (in-plane, collinear links),
    operation by operation: the general formulas must reproduce them bit for bit (the
    closed loop's logs did not change when the leg became general)."""
    import math

    l1, l2, y = GEOM.l_thigh, GEOM.l_calf, GEOM.abad_to_hip[i]
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    c0, s0 = math.cos(q0), math.sin(q0)
    x = -l1 * s1 - l2 * s12
    z = -l1 * c1 - l2 * c12
    hx, hy, hz = GEOM.hip_positions[i]
    p = (hx + x, hy + (c0 * y - s0 * z), hz + (s0 * y + c0 * z))
    dz_dq1, dz_dq2 = l1 * s1 + l2 * s12, l2 * s12
    J = (0.0, z, -l2 * c12,
         -s0 * y - c0 * z, -s0 * dz_dq1, -s0 * dz_dq2,
         c0 * y - s0 * z, c0 * dz_dq1, c0 * dz_dq2)
    return p, J


def _in_plane_ik_knee_hip(px, pz_plane, lo, hi):
    """The earlier knee and hip formulas of the default robot's IK (law of cosines between
    two collinear links), from the foot in the leg plane relative to the hip."""
    import math

    l1, l2 = GEOM.l_thigh, GEOM.l_calf
    cos_q2 = (px * px + pz_plane * pz_plane - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    q2 = min(max(-math.acos(min(max(cos_q2, -1.0), 1.0)), lo[2]), hi[2])
    a = math.atan2(-px, -pz_plane) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    a = lo[1] + (a - lo[1]) % (2.0 * math.pi)
    if a > hi[1]:
        a = hi[1] if a - hi[1] < lo[1] + 2.0 * math.pi - a else lo[1]
    return a, q2


def test_default_geometry_reproduces_the_in_plane_formulas_exactly():
    import math

    rng = np.random.default_rng(11)
    for q12 in rng.uniform(GEOM.q_lower_all - 0.5, GEOM.q_upper_all + 0.5, size=(300, 12)):
        p, J = lk.foot_positions_and_jacobians(q12)
        assert lk.foot_positions(q12) == p
        for i in range(4):
            p_ref, J_ref = _in_plane_fk_jac(*q12[3 * i : 3 * i + 3].tolist(), i)
            assert p[i] == p_ref and J[i] == J_ref  # bit for bit
        targets = np.array(p) + rng.normal(scale=0.1, size=(4, 3))
        q_ik = lk.leg_ik(targets)[0]
        for i in range(4):
            q0 = q_ik[3 * i]
            hx, hy, hz = GEOM.hip_positions[i]
            px, py, pz = (targets[i] - [hx, hy, hz]).tolist()
            z = -math.sin(q0) * py + math.cos(q0) * pz
            assert (q_ik[3 * i + 1], q_ik[3 * i + 2]) == _in_plane_ik_knee_hip(px, z, LO, HI)


# --- General legs: offsets in x, y, z, axis signs, knee directions ------------------------


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _general_geometry(rng: np.random.Generator) -> lk.LegGeometry:
    """A random quadruped: offsets with x, y and z parts, random axis signs and knee
    directions, per-leg limits (some spanning more than a turn)."""
    side = np.array([1.0, -1.0, 1.0, -1.0])
    front = np.array([1.0, 1.0, -1.0, -1.0])
    hip_positions = np.column_stack([0.25 * front, 0.08 * side, rng.uniform(-0.02, 0.02, 4)])
    hip_offsets = np.column_stack([rng.uniform(-0.06, 0.06, 4), rng.uniform(0.0, 0.1, 4) * side,
                                   rng.uniform(-0.03, 0.03, 4)])
    knee_offsets = np.column_stack([rng.uniform(-0.05, 0.05, 4), rng.uniform(0.0, 0.1, 4) * side,
                                    -rng.uniform(0.15, 0.3, 4)])
    foot_offsets = np.column_stack([rng.uniform(-0.09, 0.09, 4), rng.uniform(0.0, 0.03, 4) * side,
                                    -rng.uniform(0.15, 0.35, 4)])
    signs = rng.choice([-1, 1], size=(4, 3))
    knees = rng.choice([-1, 1], size=4)
    lo = np.tile([-0.8, -1.2, -9.4], (4, 1))
    hi = np.tile([0.8, 4.0, 9.4], (4, 1))
    return lk.LegGeometry(
        hip_positions=hip_positions.tolist(), hip_offsets=hip_offsets.tolist(),
        knee_offsets=knee_offsets.tolist(), foot_offsets=foot_offsets.tolist(),
        axis_signs=signs.tolist(), knee_directions=knees.tolist(), foot_radius=0.025,
        q_lower=lo.tolist(), q_upper=hi.tolist())


def _fk_matrices(q_leg, geom: lk.LegGeometry, i: int) -> np.ndarray:
    """p_BF = p_BH + Rx(s0 q0) (d_hip + Ry(s1 q1) (d_knee + Ry(s2 q2) d_foot)), by matrices."""
    s0, s1, s2 = geom.axis_signs[i]
    q0, q1, q2 = q_leg
    return np.array(geom.hip_positions[i]) + _rx(s0 * q0) @ (
        np.array(geom.hip_offsets[i]) + _ry(s1 * q1) @ (
            np.array(geom.knee_offsets[i]) + _ry(s2 * q2) @ np.array(geom.foot_offsets[i])))


def _bend(q_knee: float, geom: lk.LegGeometry, i: int) -> float:
    """The angle from the thigh to the shank about +y in (-pi, pi] [rad]."""
    (dkx, _, dkz), (dfx, _, dfz) = geom.knee_offsets[i], geom.foot_offsets[i]
    a = geom.axis_signs[i][2] * q_knee + np.arctan2(dfx, dfz) - np.arctan2(dkx, dkz)
    return float(np.angle(np.exp(1j * a)))


def _on_ik_branch(q_leg, geom: lk.LegGeometry, i: int, margin: float = 1e-2) -> bool:
    """True if q_leg is the solution leg_ik picks: foot below the ab/ad axis in the leg
    plane, knee bent as knee_directions says, hip and knee in their wrapping windows."""
    s0 = geom.axis_signs[i][0]
    u = _rx(-s0 * q_leg[0]) @ (_fk_matrices(q_leg, geom, i) - geom.hip_positions[i])
    b = _bend(q_leg[2], geom, i) * geom.knee_directions[i]
    lo, hi = np.array(geom.q_lower[i]), np.array(geom.q_upper[i])
    mid = 0.5 * (lo + hi)
    in_window = all(max(lo[j], mid[j] - np.pi) <= q_leg[j] < min(hi[j], mid[j] + np.pi)
                    for j in (1, 2))
    return u[2] < -margin and margin < b < np.pi - margin and in_window


def _random_q(rng, geom: lk.LegGeometry, n: int) -> np.ndarray:
    """(n, 12) angles within the limits and within a turn of the limits' middle [rad]."""
    lo, hi = geom.q_lower_all, geom.q_upper_all
    mid = 0.5 * (lo + hi)
    return rng.uniform(np.maximum(lo, mid - np.pi), np.minimum(hi, mid + np.pi), size=(n, 12))


@pytest.mark.parametrize("seed", range(4))
def test_general_fk_and_jacobian(seed):
    rng = np.random.default_rng(100 + seed)
    geom = _general_geometry(rng)
    h = 1e-6
    for q12 in _random_q(rng, geom, 20):
        p, J = lk.foot_positions_and_jacobians(q12, geom)
        np.testing.assert_array_equal(lk.foot_positions(q12, geom), p)
        J = np.array(J).reshape(4, 3, 3)
        for i in range(4):
            q_leg = q12[3 * i : 3 * i + 3]
            np.testing.assert_allclose(p[i], _fk_matrices(q_leg, geom, i), atol=1e-14)
            for j in range(3):
                dq = h * np.eye(3)[j]
                dp = (_fk_matrices(q_leg + dq, geom, i) - _fk_matrices(q_leg - dq, geom, i)) / (2 * h)
                np.testing.assert_allclose(J[i][:, j], dp, atol=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_general_ik_round_trip_on_the_branch(seed):
    rng = np.random.default_rng(200 + seed)
    geom = _general_geometry(rng)
    n_same = 0
    for q12 in _random_q(rng, geom, 150):
        p = np.array(lk.foot_positions(q12, geom))
        q_ik = np.array(lk.leg_ik(p, geom=geom)[0])
        assert np.all(q_ik >= geom.q_lower_all) and np.all(q_ik <= geom.q_upper_all)
        for i in range(4):
            if _on_ik_branch(q12[3 * i : 3 * i + 3], geom, i):
                np.testing.assert_allclose(q_ik[3 * i : 3 * i + 3], q12[3 * i : 3 * i + 3],
                                           atol=1e-8)
                n_same += 1
    assert n_same > 100  # of 600 legs: the branch test is exercised


def test_knee_direction_picks_the_branch():
    # The same leg both ways: the IK bends the knee to the side it is told.
    for kd in (lk.KNEE_BACKWARD, lk.KNEE_FORWARD):
        geom = lk.LegGeometry(knee_directions=(kd,) * 4, q_lower=((-0.8, -3.0, -3.0),) * 4,
                              q_upper=((0.8, 3.0, 3.0),) * 4)
        q = lk.nominal_joint_positions(geom)
        assert np.all(np.sign(q[2::3]) == kd)
        np.testing.assert_allclose(np.array(lk.foot_positions(q, geom)),
                                   lk.nominal_foot_positions_base(geom), atol=1e-12)


def test_axis_sign_turns_the_angle_the_other_way():
    flipped = lk.LegGeometry(axis_signs=((-1, -1, -1),) * 4, knee_directions=(-1,) * 4,
                             q_lower=((-0.8, -3.0, 0.5),) * 4, q_upper=((0.8, 1.5, 2.7),) * 4)
    rng = np.random.default_rng(7)
    for q12 in _random_q_legs(rng, 10):
        np.testing.assert_allclose(fk(q12), lk.foot_positions(-q12, flipped), atol=1e-15)
    np.testing.assert_allclose(lk.nominal_joint_positions(flipped), -lk.nominal_joint_positions(),
                               atol=1e-12)


def test_wide_limits_give_the_angle_nearest_their_middle():
    # Limits of three turns (ANYmal's knees): the IK answers within half a turn of 0.
    geom = lk.LegGeometry(q_lower=((-0.8, -9.4, -9.4),) * 4, q_upper=((0.8, 9.4, 9.4),) * 4)
    q = lk.nominal_joint_positions(geom)
    np.testing.assert_allclose(q, lk.nominal_joint_positions(), atol=1e-12)
    rng = np.random.default_rng(8)
    for p in rng.uniform([-0.5, -0.5, -0.6], [0.5, 0.5, 0.3], size=(50, 4, 3)):
        q = np.array(lk.leg_ik(p, geom=geom)[0])
        assert np.all(np.isfinite(q)) and np.all(np.abs(q) <= np.pi)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("hip_positions", ((0.0, 0.0, 0.0),) * 3, "hip_positions must be 4 rows"),
        ("knee_offsets", ((0.0, 0.0, np.nan),) * 4, "knee_offsets must be 4 rows"),
        ("foot_offsets", ((0.0, 0.1, 0.0),) * 4, "foot_offsets: leg FL has no length"),
        ("axis_signs", ((1, 0, 1),) * 4, "axis_signs must be"),
        ("knee_directions", (1, -1, 0, 1), "knee_directions must be"),
        ("knee_directions", (1, -1, 1), "knee_directions must be"),
        ("q_lower", ((0.0, 0.0, 0.0),) * 4, "leg FL knee: q_lower 0.0 is not below"),
        ("foot_radius", -0.01, "foot_radius"),
    ],
)
def test_bad_geometry_raises_value_error_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=message):
        lk.LegGeometry(**{field: value})


def test_geometry_is_hashable_and_compares_by_value():
    g = lk.LegGeometry(hip_positions=[list(r) for r in GEOM.hip_positions])  # lists in
    assert g == GEOM and hash(g) == hash(GEOM)
    assert isinstance(g.hip_positions[0], tuple)
    assert lk.LegGeometry(foot_radius=0.03) != GEOM


def test_foothold_centres_sit_at_the_legs_natural_lateral_position():
    from drake_qmpc.core.leg_kinematics import (
        LegGeometry,
        foot_positions,
        foothold_centers_base,
        hip_pitch_positions_base,
    )

    # In-plane legs (the default): the hip joints themselves.
    np.testing.assert_array_equal(foothold_centers_base(), hip_pitch_positions_base())
    # A leg with lateral offsets in the thigh and shank (as Solo12's): the foot of the leg
    # hanging straight down (all angles zero) lies below the centre.
    base = LegGeometry()
    geom = dataclasses.replace(base, knee_offsets=tuple(
        (x, y + (0.03 if i % 2 == 0 else -0.03), z)
        for i, (x, y, z) in enumerate(base.knee_offsets)))
    feet = np.array(foot_positions(np.zeros(12), geom)).reshape(4, 3)
    np.testing.assert_allclose(foothold_centers_base(geom)[:, :2], feet[:, :2], atol=1e-12)
