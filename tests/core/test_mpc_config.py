"""The MPC's parameters (core/mpc_config.py): validation names the field, a variant's
settings are laid over the shared ones."""

import pytest

from drake_qmpc.core.mpc_config import MpcConfig, MpcVariantSettings


def test_config_validation_names_field():
    with pytest.raises(ValueError, match="variant"):
        MpcConfig(variant="nonlinear").validate()
    with pytest.raises(ValueError, match="w_theta"):
        MpcConfig(w_theta=[1.0, 2.0]).validate()
    with pytest.raises(ValueError, match="f_min"):
        MpcConfig(f_min=10.0, f_max=5.0).validate()


def test_config_com_fields_named():
    with pytest.raises(ValueError, match="com must be"):
        MpcConfig(com="feet").validate()
    with pytest.raises(ValueError, match="com_B"):
        MpcConfig(com_B=[0.0, 0.0]).validate()


def test_a_variant_runs_with_its_settings_over_the_shared_ones():
    cfg = MpcConfig(w_theta=[200.0, 200.0, 100.0], variants={
        "mit": MpcVariantSettings(w_theta=[25.0, 25.0, 1000.0], horizon=8)})
    mit, convex = cfg.resolved("mit"), cfg.resolved("convex")
    assert mit.variant == "mit" and mit.w_theta == [25.0, 25.0, 1000.0] and mit.horizon == 8
    assert mit.w_p == cfg.w_p and mit.variants == {}
    assert convex.variant == "convex" and convex.w_theta == cfg.w_theta and convex.variants == {}
    with pytest.raises(ValueError, match="variants.mit.horizon"):
        MpcConfig(variants={"mit": MpcVariantSettings(horizon=0)}).validate()
    with pytest.raises(ValueError, match="variant must be one of"):
        cfg.resolved("cheetah")
