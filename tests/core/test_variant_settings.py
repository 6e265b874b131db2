"""Per-variant settings (core/variant_settings.py): partial copies of a configuration
dataclass, laid over it, checked, and picklable where they are defined."""

import dataclasses
import pickle
from dataclasses import dataclass, field

import pytest

from drake_qmpc.core.mpc_config import MpcConfig, MpcVariantSettings
from drake_qmpc.core.torques import TorqueGains, TorqueVariantSettings
from drake_qmpc.core.variant_settings import (
    apply_variant_settings,
    set_fields,
    validate_variant_settings,
    variant_settings_class,
)


@dataclass
class Params:
    gain: float = 1.0
    weights: list[float] = field(default_factory=lambda: [1.0, 2.0])
    name: str = "a"

    def validate(self) -> None:
        if not self.gain > 0:
            raise ValueError(f"gain must be > 0, got {self.gain}")


Settings = variant_settings_class(Params, "Settings", exclude=("name",))


@dataclass
class Config(Params):
    variants: dict[str, Settings] = field(default_factory=dict)

    def resolved(self, variant: str) -> "Config":
        settings = self.variants.get(variant)
        if settings is None:
            return dataclasses.replace(self, variants={})
        return apply_variant_settings(self, settings, variants={})


def test_every_field_but_the_excluded_is_optional_and_unset():
    s = Settings()
    assert [f.name for f in dataclasses.fields(s)] == ["gain", "weights"]
    assert s.gain is None and s.weights is None and set_fields(s) == {}
    assert Settings.__module__ == Params.__module__


def test_the_set_fields_replace_the_shared_ones_and_share_no_list():
    settings = Settings(weights=[5.0, 6.0])
    out = apply_variant_settings(Config(gain=3.0), settings, name="b")
    assert (out.gain, out.weights, out.name) == (3.0, [5.0, 6.0], "b")
    out.weights[0] = 0.0
    assert settings.weights == [5.0, 6.0]


def test_validation_names_the_variant_and_the_field():
    validate_variant_settings(Config(variants={"x": Settings(gain=2.0)}), Params, ("x",))
    with pytest.raises(ValueError, match=r"variants\.y: unknown variant \(known: x\)"):
        validate_variant_settings(Config(variants={"y": Settings()}), Params, ("x",))
    with pytest.raises(ValueError, match=r"variants\.x\.gain must be > 0"):
        validate_variant_settings(Config(variants={"x": Settings(gain=-1.0)}), Params, ("x",))


@pytest.mark.parametrize("config", [
    MpcConfig(variants={"mit": MpcVariantSettings(w_p=[1.0, 2.0, 3.0], horizon=8)}),
    TorqueGains(variants={"convex": TorqueVariantSettings(kd_stance=[2.0, 2.0, 2.0])}),
])
def test_the_mpc_and_torque_settings_pickle(config):
    """A process pool sends scenarios by pickle: the classes are found under their names."""
    assert pickle.loads(pickle.dumps(config)) == config
