"""Each disturbance option acts, and each injected fault is survived (short simulations)."""

import numpy as np
import pytest

from drake_qmpc.core.disturbances import Faults, Push, TimeWindow
from drake_qmpc.core.estimation import TruthEstimatorNoise, contact_points_world
from drake_qmpc.core.friction import effective_to_ground_friction
from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, NOMINAL_BASE_HEIGHT
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.environment import FrictionPatch, Payload, Terrain
from drake_qmpc.scenario import Scenario
from drake_qmpc.simulate import SimulateQuadruped


def simulate(**kwargs):
    duration = kwargs.pop("duration", 1.5)
    variant = kwargs.pop("variant", "proposed")
    sc = Scenario(duration=duration, **kwargs).with_controller(variant)
    qd = MakeQuadrupedDiagram(sc)
    return qd, SimulateQuadruped(qd)


def base_xyz(res):
    return res.logs["plant_state"]["t"], res.logs["plant_state"]["x"][:, 4:7]


@pytest.mark.parametrize("direction", [np.array([1.0, 0, 0]), np.array([0, -1.0, 0])])
def test_push_moves_base_in_its_direction(direction):
    push = Push(start=0.5, duration=0.2, force=list(40.0 * direction))
    _, res = simulate(pushes=[push], duration=1.0)
    t, p = base_xyz(res)
    i = np.searchsorted(t, 0.7)
    disp = p[i] - p[np.searchsorted(t, 0.5)]
    assert np.dot(disp, direction) > 0.005  # moved along the push...
    assert np.dot(disp, direction) > 3 * abs(np.cross(disp, direction)[2])  # ...not sideways
    wrench = res.logs["push_wrench"]["x"]
    assert np.allclose(wrench[np.searchsorted(res.logs["push_wrench"]["t"], 0.6), 3:],
                       40.0 * direction)
    assert not res.fell


def test_unknown_payload_is_carried_but_not_modelled():
    qd0, res0 = simulate(duration=1.0)
    qd, res = simulate(payload=Payload(mass=3.0, offset=[0.05, 0.0, 0.05]), duration=1.0)
    m0 = qd0.plant.CalcTotalMass(qd0.plant.CreateDefaultContext())
    m = qd.plant.CalcTotalMass(qd.plant.CreateDefaultContext())
    assert m == pytest.approx(m0 + 3.0)
    assert qd.mpc.config.mass == pytest.approx(m0)  # the controller does not know
    # The heavier robot sags further below the reference than the nominal one.
    z0 = base_xyz(res0)[1][-20:, 2].mean()
    z = base_xyz(res)[1][-20:, 2].mean()
    assert z < z0 - 0.001
    assert not res.fell


def test_low_friction_lets_the_feet_slide_under_a_lateral_push():
    push = [Push(start=0.3, duration=0.6, force=[0.0, 25.0, 0.0])]

    def slide(mu):
        _, res = simulate(pushes=push, terrain=Terrain(friction=mu), duration=1.0)
        x = res.logs["plant_state"]["x"]
        feet0 = contact_points_world(x[0], DEFAULT_GEOMETRY)
        feet1 = contact_points_world(x[-1], DEFAULT_GEOMETRY)
        return np.max(np.abs(feet1[:, 1] - feet0[:, 1])), res

    slide_high, res_high = slide(0.5)
    slide_low, _ = slide(0.08)
    assert slide_low > 3 * slide_high
    assert slide_low > 0.01


def test_terrain_geometry_patches_and_step():
    sc = Scenario(duration=0.1, terrain=Terrain(
        friction=0.4, patches=[FrictionPatch(center=[1.0, 0.0], size=[0.5, 0.5], friction=0.2)],
        step_height=0.03, step_x=2.0))
    qd = MakeQuadrupedDiagram(sc)
    inspector = qd.scene_graph.model_inspector()
    names = {inspector.GetName(g) for g in inspector.GetAllGeometryIds()}
    assert {"patch_0", "step"} <= {n.split("::")[-1] for n in names}
    # Drake combines the ground's and the foot's friction; the result is the asked-for value.
    mu_g = effective_to_ground_friction(0.2, 0.5)
    assert 2 * mu_g * 0.5 / (mu_g + 0.5) == pytest.approx(0.2)
    with pytest.raises(ConfigError, match="friction"):
        Scenario(terrain=Terrain(friction=-1.0)).validate()


def test_sensor_noise_perturbs_the_estimate_reproducibly():
    noise = TruthEstimatorNoise(position=0.002, angular_velocity=0.05, seed=7)
    _, a = simulate(sensor_noise=noise, duration=0.5)
    _, b = simulate(sensor_noise=noise, duration=0.5)
    np.testing.assert_array_equal(a.logs["body_state"]["x"], b.logs["body_state"]["x"])
    true_p = a.logs["plant_state"]["x"][:, 4:7]
    est_p = a.logs["body_state"]["x"][:, 0:3]
    err = np.abs(est_p - true_p)
    assert 0.0005 < err.mean() < 0.01
    assert not a.fell


def test_qp_failures_use_counted_fallbacks_and_the_loop_keeps_running():
    faults = Faults(qp_failure=[TimeWindow(0.495, 0.795)])
    qd, res = simulate(faults=faults, duration=1.2)
    info = res.logs["solve_info"]
    t = info["t"]
    fb = info["x"][:, 1] > 0.5
    # The log at t holds the solve of t - 0.01 (see drake_qmpc.diagram._LOGS).
    inside = (t >= 0.505) & (t < 0.805)
    assert np.all(fb[inside]) and not np.any(fb[t >= 0.815])
    assert res.mpc_fallbacks == int(inside.sum())
    assert not res.fell and res.sim_time_s == pytest.approx(1.2)
    f = res.logs["contact_forces"]["x"]
    assert np.all(np.isfinite(f))
    _, p = base_xyz(res)
    assert np.max(np.abs(p[:, 2] - NOMINAL_BASE_HEIGHT)) < 0.02


def test_nan_estimate_never_reaches_the_motors():
    faults = Faults(nan_state=[TimeWindow(0.5, 0.53)])
    qd, res = simulate(faults=faults, duration=1.2)
    tau = res.logs["joint_torques"]["x"]
    assert np.all(np.isfinite(tau))
    assert res.logs["torque_info"]["x"][-1, 0] > 0  # the faults were seen and counted
    assert res.mpc_fallbacks >= 1
    assert np.all(np.isfinite(res.logs["contact_forces"]["x"]))
    assert not res.fell


def test_fall_ends_the_run_early():
    push = [Push(start=0.3, duration=0.4, force=[0.0, 300.0, 0.0])]
    _, res = simulate(pushes=push, duration=3.0)
    assert res.fell and res.fall_time_s is not None
    assert res.sim_time_s < 3.0
