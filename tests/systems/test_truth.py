import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion

from drake_qmpc.core.estimation import EstimatorConfig, TruthEstimatorNoise
from drake_qmpc.core.so3 import quat_wxyz_to_rotation
from drake_qmpc.robots.loading import CalcFootPositionsInWorld
from drake_qmpc.systems.truth import TruthEstimator
from tests.systems.conftest import standing_state


def step(system, context):
    values = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(values)


def test_outputs_match_plant(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    rng = np.random.default_rng(0)
    q = np.tile([0.1, 0.8, -1.6], 4) + rng.normal(scale=0.1, size=12)
    x = standing_state(plant, pctx, rpy=(0.1, -0.2, 0.7), p=(0.3, -0.1, 0.29), q=q)
    est = TruthEstimator(table1_model, EstimatorConfig(velocity_cutoff_hz=0.0))
    ctx = est.CreateDefaultContext()
    est.GetInputPort("plant_state").FixValue(ctx, x)
    step(est, ctx)
    np.testing.assert_allclose(est.GetOutputPort("estimated_state").Eval(ctx), x)
    # Contact points against Drake's forward kinematics of the plant.
    ctx_p = pctx.Clone()
    plant.SetPositionsAndVelocities(ctx_p, x)
    expected = CalcFootPositionsInWorld(plant, ctx_p, table1_model) - [0, 0, table1_model.foot_radius]
    np.testing.assert_allclose(est.GetOutputPort("foot_positions").Eval(ctx).reshape(4, 3),
                               expected, atol=1e-10)
    body = est.GetOutputPort("body_state").Eval(ctx)
    np.testing.assert_allclose(body[:6], [0.3, -0.1, 0.29, 0.1, -0.2, 0.7], atol=1e-10)


def test_velocity_low_pass(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    cfg = EstimatorConfig(velocity_cutoff_hz=20.0)
    est = TruthEstimator(table1_model, cfg)
    ctx = est.CreateDefaultContext()
    x0 = standing_state(plant, pctx)
    est.GetInputPort("plant_state").FixValue(ctx, x0)
    step(est, ctx)
    v = np.zeros(18)
    v[3] = 1.0  # base moving at 1 m/s in x
    est.GetInputPort("plant_state").FixValue(ctx, standing_state(plant, pctx, v=v))
    alpha = 1 - np.exp(-2 * np.pi * 20.0 * cfg.period)
    step(est, ctx)
    assert est.GetOutputPort("body_state").Eval(ctx)[6] == pytest.approx(alpha)
    for _ in range(200):
        step(est, ctx)
    assert est.GetOutputPort("body_state").Eval(ctx)[6] == pytest.approx(1.0, abs=1e-6)


def test_noise_is_seeded_and_off_by_default(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    x = standing_state(plant, pctx)

    def estimate(noise):
        est = TruthEstimator(table1_model, EstimatorConfig(velocity_cutoff_hz=0), noise)
        ctx = est.CreateDefaultContext()
        est.GetInputPort("plant_state").FixValue(ctx, x)
        ctx.SetTime(0.01)
        step(est, ctx)
        return np.array(est.GetOutputPort("estimated_state").Eval(ctx))

    np.testing.assert_array_equal(estimate(TruthEstimatorNoise()), x)
    noisy = TruthEstimatorNoise(position=0.01, angular_velocity=0.1, seed=3)
    a, b = estimate(noisy), estimate(noisy)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a[4:7] - x[4:7]).max() > 1e-4
    noisy.seed = 4
    assert not np.array_equal(estimate(noisy), a)


def test_nonfinite_measurement_keeps_previous_estimate(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    est = TruthEstimator(table1_model)
    ctx = est.CreateDefaultContext()
    x = standing_state(plant, pctx)
    est.GetInputPort("plant_state").FixValue(ctx, x)
    step(est, ctx)
    before = np.array(est.GetOutputPort("estimated_state").Eval(ctx))
    feet_before = np.array(est.GetOutputPort("foot_positions").Eval(ctx))
    bad = x.copy()
    bad[5] = np.nan
    est.GetInputPort("plant_state").FixValue(ctx, bad)
    step(est, ctx)
    # The corrupt sample never enters the filter: the previous estimate is kept as it was.
    np.testing.assert_array_equal(est.GetOutputPort("estimated_state").Eval(ctx), before)
    np.testing.assert_array_equal(est.GetOutputPort("foot_positions").Eval(ctx), feet_before)


def test_bad_config_named(table1_model):
    with pytest.raises(ValueError, match="period"):
        TruthEstimator(table1_model, EstimatorConfig(period=0.0))


def test_quaternion_to_rotation_matches_drake():
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = rng.normal(size=4)
        R = Quaternion(q / np.linalg.norm(q)).rotation()
        np.testing.assert_allclose(quat_wxyz_to_rotation(3.0 * q), R, atol=1e-12)
    assert np.all(np.isnan(quat_wxyz_to_rotation(np.zeros(4))))
