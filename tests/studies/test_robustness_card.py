"""The robustness card: its bisections find a threshold to the resolution, resume without
re-running, and each condition perturbs the scenario it says."""

import json
from concurrent.futures import Future

import pytest

from drake_qmpc.errors import ConfigError
from drake_qmpc.scenario import load_scenario
from drake_qmpc.studies import robustness_card as card
from drake_qmpc.studies.robustness_card import COLUMNS, CardConfig, run_card

#: The severity [0, 1] each condition's fake robot survives up to.
TRUE = {"push": 0.6, "payload": 0.3, "friction": 0.8, "latency": 0.1,
        "motor_strength": 0.45, "noise": 0.7}


class FakeEngine:
    """Runs nothing: a run falls iff its severity is past its condition's TRUE one (cut
    joint 2 falls). Counts the runs it was given."""

    def __init__(self):
        self.runs = 0

    def submit(self, fn, spec):
        self.runs += 1
        fut = Future()
        if spec["condition"] == "motor_cut":
            fell = int(spec["value"]) == 2
        else:
            fell = spec["severity"] > TRUE[spec["condition"]]
        row = {k: spec.get(k, "") for k in COLUMNS}
        row.update(fell=fell, fall_time_s="", wall_time_s=0.0, error="")
        fut.set_result(row)
        return fut

    def shutdown(self):
        pass


def test_the_bisections_find_each_threshold_and_a_resume_runs_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(card, "_mass", lambda robot: 10.0)
    cfg = CardConfig(seeds=2, directions=4, phases=2, iterations=5, cut_joints=(1, 2))
    engine = FakeEngine()
    result = run_card(cfg, tmp_path, executor=engine)
    res = 1.0 / 2 ** 5
    for mode, phases in (("standing", 1), ("trotting", 2)):
        cells = result["pushes"][mode]
        assert sorted(cells, key=float) == ["0.0", "90.0", "180.0", "270.0"]
        for cell in cells.values():
            assert len(cell["by_phase"]) == phases
            threshold = cell["worst_phase"]["mean"] / result["max_push_Ns"]
            assert TRUE["push"] - res <= threshold <= TRUE["push"]
    for condition, c in result["conditions"].items():
        lo, hi = c["range"]
        severity = (c["mean"] - lo) / (hi - lo)
        assert TRUE[condition] - res - 1e-9 <= severity <= TRUE[condition] + 1e-9, condition
    assert result["motor_cut"] == {"1": False, "2": True}
    assert result["crashed"] == 0
    # Per bisection 1 + 5 runs: (4 standing + 8 trotting pushes + 5 conditions) x 2 seeds,
    # and the 2 cuts x 2 seeds.
    assert engine.runs == (4 + 8 + 5) * 2 * 6 + 4 == result["runs"]
    for name in ("card.md", "card.html", "card.json", "pushes.png", "runs.csv"):
        assert (tmp_path / name).is_file(), name
    assert "data:image/png;base64," in (tmp_path / "card.html").read_text()
    again = FakeEngine()
    assert run_card(cfg, tmp_path, executor=again)["pushes"] == result["pushes"]
    assert again.runs == 0
    assert json.loads((tmp_path / "card.json").read_text())["runs"] == result["runs"]


def test_each_condition_perturbs_the_scenario():
    sc = load_scenario("trot_in_place")
    base = {"mode": "trotting", "seed": 0, "push_start_s": 1.2, "mass_kg": 10.0, "cut_s": 0.2,
            "direction_deg": 90.0, "phase": 0.5}
    push = card.perturbed(sc, {**base, "condition": "push", "value": 20.0})
    [p] = push.pushes
    assert p.force == pytest.approx([0.0, 200.0, 0.0], abs=1e-9)
    assert p.start == pytest.approx(1.0 + 0.25)  # the cycle under way at 1.2 s, at phase 0.5
    assert card.perturbed(sc, {**base, "condition": "payload", "value": 50.0}).payload.mass \
        == pytest.approx(5.0)
    assert card.perturbed(sc, {**base, "condition": "friction", "value": 0.3}).terrain.friction \
        == 0.3
    lat = card.perturbed(sc, {**base, "condition": "latency", "value": 4.0}).latency
    assert (lat.sensing, lat.actuation) == pytest.approx((0.004, 0.004))
    assert card.perturbed(sc, {**base, "condition": "motor_strength", "value": 0.5}) \
        .faults.motor_strength == 0.5
    [cut] = card.perturbed(sc, {**base, "condition": "motor_cut", "value": 5.0}).faults.motor_cuts
    assert (cut.joint, cut.start, cut.end) == (5, 1.2, pytest.approx(1.4))
    noisy = card.perturbed(sc, {**base, "condition": "noise", "value": 2.0}).sensor_noise
    assert noisy.position == pytest.approx(2 * card.NOISE[0])


@pytest.mark.parametrize("change, message", [
    ({"controller": "nosuch"}, "--controller"), ({"seeds": 0}, "--seeds"),
    ({"conditions": ("wind",)}, "unknown condition"), ({"cut_joints": (12,)}, "cut joints"),
])
def test_bad_settings_are_refused(change, message):
    with pytest.raises(ConfigError, match=message):
        CardConfig(**change).validate()
