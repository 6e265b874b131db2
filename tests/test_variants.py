"""Per-variant weights (mpc.variants, torque.variants), overlays (--weights) and the third
variant in closed loop and in a run of all controllers."""

import dataclasses
import json

import numpy as np
import pytest
import yaml

from drake_qmpc.cli import main
from drake_qmpc.errors import ConfigError
from drake_qmpc.run.artifacts import write_scenario
from drake_qmpc.scenario import load_scenario, overlay_scenario, read_overlay

SCENARIO = """name: var
duration: 0.3
mpc:
  w_p: [40, 40, 100]
  variants:
    mit: {w_theta: [25, 25, 1000], w_p: [200, 200, 5000], w_f: [0.004, 0.004, 0.004]}
    convex: {f_max: 150.0}
torque:
  kd_stance: [1, 1, 1]
  variants:
    mit: {kd_stance: [2, 2, 2]}
"""


def test_with_controller_lays_the_variant_over_the_shared_sections(tmp_path):
    path = tmp_path / "var.yaml"
    path.write_text(SCENARIO)
    sc = load_scenario(path)
    mit, convex, proposed = (sc.with_controller(v) for v in ("mit", "convex", "proposed"))
    assert mit.mpc.variant == "mit" and mit.mpc.w_p == [200, 200, 5000]
    assert mit.mpc.w_theta == [25, 25, 1000] and mit.mpc.w_f == [0.004] * 3
    assert mit.mpc.f_max == sc.mpc.f_max and mit.torque.kd_stance == [2, 2, 2]
    assert convex.mpc.f_max == 150.0 and convex.mpc.w_p == [40, 40, 100]
    assert convex.torque.kd_stance == [1, 1, 1]
    assert proposed.mpc == sc.mpc.resolved("proposed")
    assert proposed.mpc.w_theta == sc.mpc.w_theta and proposed.mpc.f_max == sc.mpc.f_max
    # The shared scenario is not modified; the resolved one has no variants left.
    assert sc.mpc.w_p == [40, 40, 100] and set(sc.mpc.variants) == {"mit", "convex"}
    assert mit.mpc.variants == {} and mit.torque.variants == {}
    # What a run records: the resolved values, which load back to the same configuration.
    write_scenario(tmp_path / "scenario.yaml", mit)
    dumped = yaml.safe_load((tmp_path / "scenario.yaml").read_text())
    assert dumped["mpc"]["w_p"] == [200, 200, 5000] and dumped["mpc"]["variant"] == "mit"
    assert "variants" not in dumped["mpc"] or not dumped["mpc"]["variants"]
    again = load_scenario(tmp_path / "scenario.yaml")
    assert again.mpc == mit.mpc and again.torque == mit.torque
    with pytest.raises(ConfigError, match="controller must be one of"):
        sc.with_controller("cheetah")


def test_overlays_deep_merge_over_the_file(tmp_path):
    best = tmp_path / "best.yaml"
    best.write_text("mpc: {variants: {convex: {w_theta: [1, 2, 3]}}}\n")
    sc = load_scenario("trot_in_place", overlays=[best, {"mpc": {"horizon": 8}}])
    assert sc.mpc.horizon == 8
    convex = sc.with_controller("convex")
    assert convex.mpc.w_theta == [1, 2, 3] and convex.mpc.horizon == 8
    base = load_scenario("trot_in_place")
    # The file's own settings of other variants are kept (merged key by key).
    assert sc.mpc.variants.get("mit") == base.mpc.variants.get("mit")
    assert sc.with_controller("proposed").mpc == dataclasses.replace(
        base.with_controller("proposed").mpc, horizon=8)
    # The same overlay over a Scenario object.
    assert overlay_scenario(base, [best]).with_controller("convex").mpc.w_theta == [1, 2, 3]


@pytest.mark.parametrize(("text", "expected"), [
    (None, "weights file not found: "),
    ("mpc: [", "invalid YAML at line"),
    ("- 1", "expected a mapping of scenario fields"),
    ("mpc: {variants: {mit: {w_q: [1, 1, 1]}}}", "mpc.variants.mit.w_q: unknown key"),
])
def test_a_bad_overlay_names_its_file_and_field(tmp_path, text, expected):
    path = tmp_path / "best.yaml"
    if text is not None:
        path.write_text(text + "\n")
    with pytest.raises(ConfigError) as info:
        read_overlay(path)
    assert expected in str(info.value) and "\n" not in str(info.value)
    if text is not None:
        assert str(info.value).startswith(str(path))


def test_qmpc_run_weights_bad_key_exits_2(tmp_path, capsys):
    path = tmp_path / "best.yaml"
    path.write_text("mpc: {variants: {mit: {w_thetaa: [1, 1, 1]}}}\n")
    code = main(["run", "stand", "--weights", str(path), "--out", str(tmp_path / "o"),
                 "--no-replay"])
    assert code == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("qmpc:")]
    assert err == [f"qmpc: error: {path}: mpc.variants.mit.w_thetaa: unknown key (known: "
                   + err[0].split("(known: ")[1]]
    assert not (tmp_path / "o").exists()


def test_run_all_controllers_with_weights(tmp_path, capsys):
    best = tmp_path / "best.yaml"
    best.write_text("mpc: {variants: {mit: {w_omega: [0.0, 0.0, 31.0]}}}\n")
    out = tmp_path / "all"
    assert main(["run", "stand", "--controller", "all", "--weights", str(best), "--out",
                 str(out), "--duration", "0.3", "--no-replay", "--no-plots"]) == 0
    for c in ("proposed", "convex", "mit"):
        assert (out / c / "metrics.json").is_file() and (out / c / "log.npz").is_file()
    assert set(json.loads((out / "summary.json").read_text())) == {"proposed", "convex", "mit"}
    # --no-plots: none, neither per controller nor together (plots: tests/run/test_runner.py)
    assert not list(out.rglob("*.png"))
    rec = yaml.safe_load((out / "mit" / "scenario.yaml").read_text())
    assert rec["mpc"]["variant"] == "mit" and rec["mpc"]["w_omega"] == [0.0, 0.0, 31.0]
    rec = yaml.safe_load((out / "convex" / "scenario.yaml").read_text())
    assert rec["mpc"]["variant"] == "convex" and rec["mpc"]["w_omega"] != [0.0, 0.0, 31.0]


def test_the_shipped_mit_weights_are_mits_proportions():
    """The shipped default of mit where no tuned set exists: MIT's Q (ConvexMPCLocomotion.cpp)
    x 100, force weight alpha x 100, in this project's order."""
    for name in ("stand", "trot_in_place", "trot_straight"):
        mpc = load_scenario(name).with_controller("mit").mpc
        np.testing.assert_allclose(mpc.w_theta, [25, 25, 1000])
        np.testing.assert_allclose(mpc.w_p, [200, 200, 5000])
        np.testing.assert_allclose(mpc.w_omega, [0, 0, 30])
        np.testing.assert_allclose(mpc.w_pdot, [20, 20, 10])


def test_the_tuned_experiments_ship_each_variants_tuned_set():
    """stand_attitude and trot_circle_attitude carry the tuning study's sets
    (docs/tuning/study/final.json), every variant its own."""
    import json
    from pathlib import Path

    final = json.loads((Path(__file__).resolve().parent.parent / "docs" / "tuning" / "study"
                        / "final.json").read_text())
    for name in ("stand_attitude", "trot_circle_attitude"):
        sc = load_scenario(name)
        for variant, tuned in final[name]["variants"].items():
            mpc = sc.with_controller(variant).mpc
            for field, value in tuned["overlay"].items():
                np.testing.assert_allclose(getattr(mpc, field), value, rtol=1e-3,
                                           err_msg=f"{name} {variant} {field}")
