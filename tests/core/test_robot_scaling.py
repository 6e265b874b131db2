"""The scenario values derived from a robot's size: the paper's robot gets the paper's
command limits back, others scale with their own size (never table1's)."""

import dataclasses

import numpy as np
import pytest

from drake_qmpc.core.command import CommandLimits
from drake_qmpc.core.robot_scaling import derived_defaults, robot_size


def test_the_paper_robot_gets_its_own_command_limits_back(table1_model):
    limits = derived_defaults(table1_model)["command_limits"]
    assert CommandLimits(**limits) == CommandLimits()  # the paper's robot's, the defaults
    assert derived_defaults(table1_model)["references"]["all"]["base_height"] == 0.30


def _scaled(model, k: float, mass: float = 1.0):
    """``model`` with every length times ``k`` and its mass times ``mass``."""
    g = model.geometry
    geometry = dataclasses.replace(g, **{
        name: (np.array(getattr(g, name)) * k).tolist()
        for name in ("hip_positions", "hip_offsets", "knee_offsets", "foot_offsets")},
        foot_radius=g.foot_radius * k)
    legs = dataclasses.replace(model.leg_inertia,
                               masses=(np.array(model.leg_inertia.masses) * mass).tolist())
    return dataclasses.replace(model, geometry=geometry, foot_radius=model.foot_radius * k,
                               nominal_base_height=model.nominal_base_height * k,
                               mass=model.mass * mass, leg_inertia=legs)


def test_a_robot_twice_as_tall_gets_a_range_about_its_own_stance(table1_model):
    tall = _scaled(table1_model, 2.0, mass=8.0)
    size = robot_size(tall)
    assert size.height == pytest.approx(0.60)
    d = derived_defaults(tall)
    lim = d["command_limits"]
    assert lim["height_min"] == pytest.approx(0.36) and lim["height_max"] == pytest.approx(0.68)
    assert lim["height_min"] < size.height < lim["height_max"]
    # Froude: speeds by sqrt(2), the yaw rate by 1/sqrt(2).
    assert lim["v_x_max"] == pytest.approx(1.5 * np.sqrt(2), abs=0.005)
    assert lim["yaw_rate_max"] == pytest.approx(1.5 / np.sqrt(2), abs=0.005)
    assert d["references"]["all"]["base_height"] == pytest.approx(0.60)
    small = derived_defaults(table1_model)
    for key in ("kp_cartesian", "kd_cartesian", "kp_swing", "kd_swing", "kd_stance"):
        assert d["torque"][key][0] > small["torque"][key][0]  # heavier: stiffer
    assert d["mpc"]["f_max"] == pytest.approx(8 * small["mpc"]["f_max"], rel=0.02)
    assert d["mpc"]["w_f"][0] == pytest.approx(small["mpc"]["w_f"][0] / 64, rel=0.05)  # 2 digits
    assert d["gait"]["swing_height"] == pytest.approx(2 * small["gait"]["swing_height"],
                                                      abs=0.01)


def test_the_height_range_stops_short_of_straight_legs(table1_model):
    # Feet 0.40 m below the hips of 0.44 m legs: 0.95 L = 0.418 m caps the top.
    deep = dataclasses.replace(table1_model, nominal_base_height=0.42)
    lim = derived_defaults(deep)["command_limits"]
    assert lim["height_max"] == pytest.approx(0.42 + 0.018)


def test_amplitudes_shrink_where_the_legs_cannot_follow(table1_model):
    # Near-straight legs at the stance: little room to tilt.
    deep = dataclasses.replace(table1_model, nominal_base_height=0.40)
    refs = derived_defaults(deep)["references"]["stand_attitude"]
    assert 0 < refs["roll_amplitude"] < 0.4487989505128276
    assert 0 < refs["pitch_amplitude"] < 0.4487989505128276


def test_a_robot_without_mass_is_refused(table1_model):
    with pytest.raises(ValueError, match="mass"):
        derived_defaults(dataclasses.replace(table1_model, mass=0.0))
