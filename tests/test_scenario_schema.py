"""The scenario schema: loadable by Drake's yaml_load_typed, typed reference parameters,
and every bad file a ConfigError naming the file and the field's full path."""

import dataclasses

import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from drake_qmpc.cli import main
from drake_qmpc.core.experiments import StandParams, TrotStraightParams
from drake_qmpc.errors import ConfigError
from drake_qmpc.scenario import Scenario, check_yaml, list_scenarios, load_scenario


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


def test_the_reference_is_chosen_by_its_tag(tmp_path):
    sc = yaml_load_typed(schema=Scenario, data="reference: !TrotStraightParams {cruise_speed: 0.4}",
                         defaults=Scenario())
    assert sc.reference == TrotStraightParams(cruise_speed=0.4)
    ref = sc.make_reference()
    assert ref.name == "trot_straight"
    # An untagged mapping is the union's first type, as in Drake's C++ loader.
    sc = yaml_load_typed(schema=Scenario, data="reference: {duration: 2.0}", defaults=Scenario())
    assert sc.reference == StandParams(duration=2.0)


@pytest.mark.parametrize("name", sorted(list_scenarios()))
def test_a_dumped_scenario_loads_back_the_same(tmp_path, name):
    """run.py writes scenario.yaml with yaml_dump_typed: it must load back unchanged
    (the reference's tag, Drake's MultibodyPlantConfig and SimulatorConfig)."""
    sc = load_scenario(name)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml_dump_typed(sc))
    again = load_scenario(path)
    assert type(again.reference) is type(sc.reference) and again.reference == sc.reference
    assert yaml_dump_typed(again) == yaml_dump_typed(sc)


# (YAML text, the message after "bad.yaml: ", exactly or as its start)
BAD = {
    "int_from_word": ("mpc: {horizon: ten}", "mpc.horizon: expected an integer, got 'ten'"),
    "int_from_fraction": ("mpc: {qp: {osqp_max_iter: 1.5}}",
                          "mpc.qp.osqp_max_iter: expected an integer, got 1.5"),
    "list_from_scalar": ("mpc: {w_theta: 300.0}",
                         "mpc.w_theta: expected a list of numbers, got 300.0"),
    "number_from_word": ("pushes: [{start: soon}]",
                         "pushes[0].start: expected a number, got 'soon'"),
    "string_from_number": ("gait: {name: 3}", "gait.name: expected a string, got 3"),
    "bool_from_number": ("mpc_mass_from_plant: 1",
                         "mpc_mass_from_plant: expected true or false, got 1"),
    "section_from_scalar": ("terrain: 0.3",
                            "terrain: expected a mapping (the fields of Terrain), got 0.3"),
    "empty_section": ("mpc:", "mpc: expected a mapping (the fields of MpcConfig), got null"),
    "nested_typo": ("mpc: {qp: {osqp_eps: 1.0e-4}}",
                    "mpc.qp.osqp_eps: unknown key (known: osqp_eps_abs, osqp_eps_rel,"),
    "top_level_typo": ("gaitt: {name: trot}", "gaitt: unknown key (known: name, "),
    "drake_struct_typo": ("plant: {multibody: {time_stp: 0.002}}",
                          "plant.multibody.time_stp: unknown key (known: time_step, "),
    "moved_key": ("plant: {time_step: 0.002}",
                  "plant.time_step: unknown key (known: multibody, "),
    "unknown_tag": ("reference: !Gallop {}", (
        "reference: unknown tag !Gallop (known: !StandParams, !TrotStraightParams, "
        "!StandAttitudeParams, !TrotCircleAttitudeParams, !CommandTimelineParams)")),
    "reference_typo": ("reference: !TrotStraightParams {cruise_sped: 0.4}",
                       "reference.cruise_sped: unknown key (known: settle_time, "),
    "tag_on_plain_section": ("gait: !GaitConfig {name: trot}",
                             "gait: unexpected tag !GaitConfig"),
    "old_reference_layout": ("reference: {name: stand, params: {duration: 3.0}}",
                             "reference.name: unknown key (known: duration, "),
    # Values of the right type but out of range: validate(), prefixed with the section.
    "range": ("mpc: {horizon: 0}", "mpc.horizon must be a positive integer, got 0"),
    "range_nested": ("mpc: {qp: {osqp_eps_abs: -1.0}}",
                     "mpc.qp.osqp_eps_abs must be >= 0, got -1.0"),
    "range_reference": ("reference: !TrotStraightParams {cruise_speed: -0.4}",
                        "reference.cruise_speed must be > 0, got -0.4"),
    "range_list_item": ("pushes: [{}, {duration: 0.0}]",
                        "pushes[1].duration must be > 0, got 0.0"),
    "range_drake_struct": ("plant: {multibody: {discrete_contact_approximation: tamsi}}",
                           "plant.multibody.discrete_contact_approximation must be one of"),
    "range_top_level": ("mpc_period: 0.0", "mpc_period must be > 0, got 0.0"),
    "range_gait": ("gait: {duty_factor: 1.5}", "gait.duty_factor must be in (0, 1]"),
    "range_sensor_noise": ("sensor_noise: {position: -1.0}",
                           "sensor_noise.position must be >= 0, got -1.0"),
    "drake_simulator_value": ("simulator: {target_realtime_rate: fast}",
                              "simulator.target_realtime_rate: expected a number, got 'fast'"),
    "range_drake_simulator": ("simulator: {integration_scheme: rk9}",
                              "simulator.integration_scheme must be one of ["),
    "variant_name": ("mpc: {variants: {cheetah: {w_p: [1, 1, 1]}}}",
                     "mpc.variants.cheetah: unknown variant (known: proposed, convex, mit)"),
    "variant_field": ("mpc: {variants: {mit: {w_q: [1, 1, 1]}}}",
                      "mpc.variants.mit.w_q: unknown key (known: horizon, dt, "),
    "variant_value": ("mpc: {variants: {convex: {w_p: [1, -1, 1]}}}",
                      "mpc.variants.convex.w_p must be 3 nonnegative weights"),
    "variant_type": ("mpc: {variants: {mit: {horizon: ten}}}",
                     "mpc.variants.mit.horizon: expected an integer, got 'ten'"),
    "torque_variant_name": ("torque: {variants: {convx: {kd_stance: [1, 1, 1]}}}",
                            "torque.variants.convx: unknown variant (known: proposed, "),
    "torque_variant_value": ("torque: {variants: {mit: {kd_stance: [1, -1, 1]}}}",
                             "torque.variants.mit.kd_stance must be 3 nonnegative numbers"),
    "mu_infinite": ("mpc: {mu: .inf}", "mpc.mu must be finite and >= 0, got inf"),
    "horizon_too_long": ("mpc: {horizon: 1000}", "mpc.horizon must be <= 100 steps"),
    "variant_horizon_too_long": ("mpc: {variants: {mit: {horizon: 101}}}",
                                 "mpc.variants.mit.horizon must be <= 100 steps"),
    # Periods and delays: whole steps of the plant's 1 ms (or its own time_step).
    "mpc_period_between_steps": ("mpc_period: 0.0125", (
        "mpc_period must be a whole number of the plant's steps (plant.multibody.time_step "
        "0.001 s), got 0.0125")),
    "mpc_period_below_a_step": ("mpc_period: 0.0005", "mpc_period must be a whole number"),
    "reference_period": ("reference_period: 0.0015", "reference_period must be a whole number"),
    "estimator_period": ("estimator: {period: 0.0025}", "estimator.period must be a whole"),
    "torque_period": ("torque: {period: 0.0015}", "torque.period must be a whole"),
    "torque_variant_period": ("torque: {variants: {mit: {period: 0.0015}}}",
                              "torque.variants.mit.period must be a whole"),
    "latency": ("latency: {sensing: 0.0025}", "latency.sensing must be a whole"),
    "imu_rate": ("sensors: {imu: {rate_hz: 300.0}}", (
        "sensors.imu.rate_hz: its period must be a whole number of the plant's steps "
        "(plant.multibody.time_step 0.001 s), got 300 Hz")),
    "period_of_another_step": ("plant: {multibody: {time_step: 0.005}}", (
        "reference_period must be a whole number of the plant's steps "
        "(plant.multibody.time_step 0.005 s), got 0.002")),
    "duplicate_key": ("mpc:\n  horizon: 5\n  horizon: 6",
                      "mpc.horizon: duplicate key (lines 2 and 3)"),
    "syntax": ("reference: [", "invalid YAML at line 2, column 1: "),
    "not_a_mapping": ("- 1\n- 2", "expected a mapping of scenario fields, got [1, 2]"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_file_names_the_file_the_section_and_the_field(tmp_path, case):
    text, expected = BAD[case]
    path = tmp_path / "bad.yaml"
    path.write_text(text + "\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: {expected}"), message


def test_periods_of_whole_steps_are_taken_to_rounding(tmp_path):
    path = tmp_path / "fine.yaml"
    path.write_text("plant: {multibody: {time_step: 0.0005}}\nmpc_period: 0.0105\n"
                    "reference_period: 0.0005\ntorque: {period: 0.0015}\n"
                    "latency: {sensing: 0.003, actuation: 0.0}\n"
                    "sensors: {imu: {rate_hz: 400.0}}\n")
    sc = load_scenario(path)
    assert (sc.mpc_period, sc.reference_period, sc.torque.period) == (0.0105, 0.0005, 0.0015)
    path.write_text("mpc_period: 0.030000000000000002\n")  # 0.1 + 0.2 - 0.27, say
    assert load_scenario(path).mpc_period == pytest.approx(0.03)


def test_a_bad_value_of_a_weights_file_names_the_weights_file(tmp_path):
    from drake_qmpc.scenario import overlay_scenario

    weights = tmp_path / "best.yaml"
    for text, expected in [
            ("mpc: {variants: {mitt: {w_f: [1.0, 1.0, 1.0]}}}",
             "mpc.variants.mitt: unknown variant (known: proposed, convex, mit)"),
            ("torque: {variants: {convx: {kp_swing: [1.0, 1.0, 1.0]}}}",
             "torque.variants.convx: unknown variant"),
            ("mpc: {f_min: 500.0}", "mpc.f_min must be in [0, f_max = 160.0], got 500.0"),
            ("mpc: {horizon: 5, horizon: 6}", "mpc.horizon: duplicate key (lines 1 and 1)")]:
        weights.write_text(text + "\n")
        for load in (lambda: load_scenario("stand", overlays=[weights]),
                     lambda: overlay_scenario(load_scenario("stand"), [weights])):
            with pytest.raises(ConfigError) as info:
                load()
            assert str(info.value).startswith(f"{weights}: {expected}"), info.value
    # What the scenario file sets is still the scenario file's.
    scenario = tmp_path / "s.yaml"
    scenario.write_text("mpc: {f_max: 10.0, f_min: 20.0}\n")
    weights.write_text("mpc: {w_p: [1.0, 1.0, 1.0]}\n")
    with pytest.raises(ConfigError, match=f"^{scenario}: mpc.f_min must be in"):
        load_scenario(scenario, overlays=[weights])


def test_check_yaml_accepts_what_drake_converts():
    ok = {"duration": 1, "mpc": {"dt": "5e-2", "horizon": 10.0, "qp": {"refine": "true"}},
          "gait": {"phase_offsets": None}, "pushes": [], "reference": {"_tag": "!StandParams"}}
    assert check_yaml(ok, Scenario) is None
    sc = yaml_load_typed(schema=Scenario, data="duration: 1\nmpc: {dt: 5e-2, horizon: 10.0}",
                         defaults=Scenario())
    assert sc.mpc.dt == 0.05 and sc.mpc.horizon == 10


def test_a_bad_value_set_in_python_is_named_too():
    sc = Scenario()
    sc.mpc.w_theta = 300.0
    with pytest.raises(ConfigError, match=r"^mpc\.w_theta must be 3 nonnegative weights"):
        sc.validate()
    sc = Scenario(reference=TrotStraightParams(yaw_rate=0.0))
    with pytest.raises(ConfigError, match=r"^reference\.yaw_rate must be > 0"):
        sc.make_reference()


def test_qmpc_run_of_a_bad_file_exits_2_with_one_line(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\nmpc:\n  horizon: ten\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-replay"]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines()
           if ln.strip() and not ln.startswith("WARNING:drake")]
    assert err == [f"qmpc: error: {path}: mpc.horizon: expected an integer, got 'ten'"]
    assert not (tmp_path / "out").exists()


def test_the_simulator_config_is_applied(monkeypatch):
    from drake_qmpc import diagram, simulate

    applied = []

    def spy(config, simulator):
        applied.append(config.target_realtime_rate)
        real_apply(config, simulator)

    real_apply = simulate.ApplySimulatorConfig
    monkeypatch.setattr(simulate, "ApplySimulatorConfig", spy)
    sc = yaml_load_typed(schema=Scenario, data="simulator: {target_realtime_rate: 50.0}",
                         defaults=Scenario(duration=0.05))
    sc.validate()
    simulate.SimulateQuadruped(diagram.MakeQuadrupedDiagram(sc))
    assert applied == [50.0]


def test_a_gait_named_in_a_file_takes_its_own_table_row(tmp_path):
    # The Scenario's default gait is "stand" (duty 1, swing 0): a file naming "trot" and
    # nothing else must get the trot's row, not the stand's values filled in beforehand.
    path = tmp_path / "trot.yaml"
    path.write_text("gait:\n  name: trot\n  start_time: 0.5\n")
    gait = load_scenario(path).gait
    assert (gait.name, gait.period, gait.duty_factor) == ("trot", 0.5, 0.5)
    from drake_qmpc.core.gait import Gait
    assert not Gait(gait).is_static
