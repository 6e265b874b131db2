"""``qmpc compare --quick``: the runs, the statistics, the report, the resume."""

import json

import pytest

from drake_qmpc.cli import main
from drake_qmpc.studies.compare import CONDITIONS, draw, make_specs


def test_a_seed_is_the_same_perturbation_for_every_variant_and_not_the_tunings():
    specs = make_specs(["stand_attitude"], ["table1"], 2, quick=True)
    assert len(specs) == 6
    by_seed = {}
    for s in specs:
        key = {k: s[k] for k in ("friction", "payload_kg", "push_heading", "push_start_s")}
        by_seed.setdefault(s["seed"], []).append(key)
    for seed, draws in by_seed.items():
        assert all(d == draws[0] for d in draws), seed
    assert by_seed[0][0] != by_seed[1][0]
    d = draw(0, 12.4, 30.0)
    assert 0.5 <= d["friction"] <= 0.9 and 0 <= d["payload_kg"] <= 1.24
    assert d["push_Ns"] == pytest.approx(3.1)
    assert {"stand_tilt_hold", "trot_tilt_hold", "trot_fast_turn", "trot_fast_turn+latency"} \
        <= set(CONDITIONS)


def test_qmpc_compare_quick_writes_the_report_and_resumes_without_rerunning(tmp_path, capsys):
    out = tmp_path / "cmp"
    argv = ["compare", "--quick", "--conditions", "stand_attitude", "--seeds", "2",
            "--tuned", "none", "--jobs", "1", "--out", str(out)]
    assert main(argv) == 0
    result = json.loads((out / "results.json").read_text())
    assert result["runs"] == 6 and result["crashed"] == 0
    cell = result["summary"]["cells"]["stand_attitude"]["table1"]
    for v in ("proposed", "convex", "mit"):
        assert cell[v]["runs"] == 2 and cell[v]["score"]["n"] == 2
        assert cell[v]["score"]["lo"] <= cell[v]["score"]["mean"] <= cell[v]["score"]["hi"]
    verdicts = {c["verdict"] for c in result["summary"]["comparisons"]}
    assert verdicts <= {"better", "worse", "tie"}
    md = (out / "report.md").read_text()
    assert "| stand_attitude | table1 |" in md and "## What holds" in md
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= 1 and "<table>" in page
    capsys.readouterr()
    assert main(argv) == 0  # resumed: every run is in runs.csv
    assert json.loads((out / "results.json").read_text())["session_wall_s"] < \
        result["session_wall_s"]


@pytest.mark.parametrize("argv, message", [
    (["--conditions", "nosuch"], "--conditions: unknown 'nosuch'"),
    (["--seeds", "1"], "--seeds must be >= 2"),
    (["--tuned", "/nonexistent"], "no tuned sets for table1 on stand_attitude"),
])
def test_bad_input_exits_2_naming_the_option(argv, message, tmp_path, capsys):
    assert main(["compare", "--quick", *argv, "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
