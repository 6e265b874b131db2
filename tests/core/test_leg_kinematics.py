"""Tests of drake_qmpc.core.leg_kinematics: closed forms, finite differences, and the Drake
plant built from models/quadruped.urdf (a MultibodyPlant only, no Simulator)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import Role, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc import robot
from drake_qmpc.core import leg_kinematics as lk

GEOM = lk.DEFAULT_GEOMETRY
LO, HI = np.array(GEOM.q_lower), np.array(GEOM.q_upper)


@pytest.fixture(scope="module")
def drake_plant():
    builder = DiagramBuilder()
    plant, _, _ = robot.AddQuadruped(builder)
    diagram = builder.Build()
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    return plant, context


def _random_q_legs(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 12) joint angles uniformly within the limits [rad]."""
    return rng.uniform(GEOM.q_lower_all, GEOM.q_upper_all, size=(n, 12))


def _set_state(plant, context, q12, X_WB):
    plant.SetFreeBodyPose(context, plant.GetBodyByName("base"), X_WB)
    q = plant.GetPositions(context)
    q[robot.joint_position_indices(plant)] = q12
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
    for k, name in enumerate(robot.JOINT_NAMES):
        joint = plant.GetJointByName(name)
        assert joint.position_lower_limits()[0] == pytest.approx(LO[k % 3])
        assert joint.position_upper_limits()[0] == pytest.approx(HI[k % 3])
    assert robot.FOOT_RADIUS == GEOM.foot_radius


def test_foot_sphere_radius_in_scene_graph():
    builder = DiagramBuilder()
    plant, scene_graph, _ = robot.AddQuadruped(builder)
    inspector = scene_graph.model_inspector()
    for body_name in robot.FOOT_BODY_NAMES:
        (gid,) = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(body_name))
        shape = inspector.GetShape(gid)
        assert isinstance(shape, Sphere)
        assert shape.radius() == pytest.approx(GEOM.foot_radius)
        X_CG = inspector.GetPoseInFrame(gid)
        np.testing.assert_allclose(X_CG.translation(), robot.P_CF_C, atol=1e-15)
        assert inspector.GetProperties(gid, Role.kProximity) is not None


def test_fk_matches_drake_at_random_configurations(drake_plant):
    plant, context = drake_plant
    rng = np.random.default_rng(1)
    for q12 in _random_q_legs(rng, 40):
        X_WB = RigidTransform(RollPitchYaw(rng.uniform(-0.5, 0.5, 3)), rng.uniform(-1, 1, 3))
        _set_state(plant, context, q12, X_WB)
        p_WF_drake = robot.CalcFootPositionsInWorld(plant, context)
        p_BF_drake = np.stack([X_WB.inverse().multiply(p) for p in p_WF_drake])
        np.testing.assert_allclose(fk(q12), p_BF_drake, atol=1e-12)
        # Also through CalcPointsPositions, expressed directly in the base frame; and the
        # positions of foot_positions_and_jacobians are the same numbers.
        positions, _ = fk_jac(q12)
        np.testing.assert_array_equal(positions, fk(q12))
        base_frame = plant.GetFrameByName("base")
        for i, body_name in enumerate(robot.FOOT_BODY_NAMES):
            p = plant.CalcPointsPositions(
                context, plant.GetFrameByName(body_name), robot.P_CF_C, base_frame
            )
            np.testing.assert_allclose(positions[i], p[:, 0], atol=1e-12)


def test_jacobian_matches_drake(drake_plant):
    plant, context = drake_plant
    rng = np.random.default_rng(2)
    base_frame = plant.GetFrameByName("base")
    v_idx = robot.joint_velocity_indices(plant)
    for q12 in _random_q_legs(rng, 20):
        X_WB = RigidTransform(RollPitchYaw(rng.uniform(-0.5, 0.5, 3)), rng.uniform(-1, 1, 3))
        _set_state(plant, context, q12, X_WB)
        _, jacobians = fk_jac(q12)
        for i, body_name in enumerate(robot.FOOT_BODY_NAMES):
            J_full = plant.CalcJacobianTranslationalVelocity(
                context,
                JacobianWrtVariable.kV,
                plant.GetFrameByName(body_name),
                robot.P_CF_C,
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
