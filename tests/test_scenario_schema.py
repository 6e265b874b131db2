"""The scenario schema stays loadable by Drake's yaml_load_typed."""

import dataclasses

import pytest
from pydrake.common.yaml import yaml_load_typed

from drake_qmpc.errors import ConfigError
from drake_qmpc.scenario import Scenario, load_scenario


def _walk(cls, seen=None):
    seen = seen or set()
    if cls in seen:
        return
    seen.add(cls)
    yield cls
    for f in dataclasses.fields(cls):
        t = f.type
        args = getattr(t, "__args__", ())
        for sub in (t, *args):
            if isinstance(sub, type) and dataclasses.is_dataclass(sub):
                yield from _walk(sub, seen)


def test_field_types_are_types_not_strings():
    """yaml_load_typed reads dataclasses.fields(...).type: postponed annotations
    (from __future__ import annotations) turn them into strings and break loading."""
    for cls in _walk(Scenario):
        for f in dataclasses.fields(cls):
            assert not isinstance(f.type, str), f"{cls.__name__}.{f.name}: {f.type!r}"


def test_nested_keys_load_and_typos_are_named(tmp_path):
    sc = yaml_load_typed(schema=Scenario, data=(
        "name: x\nmpc: {variant: convex, horizon: 5, w_p: [1, 2, 3]}\n"
        "pushes:\n  - {start: 1.0, duration: 0.1, force: [0, 20, 0]}\n"
        "terrain: {friction: 0.3}\nsensor_noise: {position: 0.001, seed: 4}\n"
        "faults: {qp_failure: [{start: 1.0, end: 1.2}]}\n"), defaults=Scenario())
    assert sc.mpc.variant == "convex" and sc.mpc.horizon == 5 and sc.mpc.w_p == [1, 2, 3]
    assert sc.pushes[0].force == [0, 20, 0] and sc.terrain.friction == 0.3
    assert sc.faults.qp_failure[0].end == 1.2 and sc.sensor_noise.seed == 4
    bad = tmp_path / "bad.yaml"
    bad.write_text("mpc: {horizn: 5}\n")
    with pytest.raises(ConfigError, match="horizn"):
        load_scenario(bad)
