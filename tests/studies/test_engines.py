"""The engines: local processes and Ray give the same rows; a bad engine, jobs or address is
one ConfigError naming the option."""

import json
import subprocess
import sys

import pytest

from drake_qmpc.errors import ConfigError
from drake_qmpc.studies import grid
from drake_qmpc.studies.engines import make_engine
from drake_qmpc.studies.rows import run_sweep

SHORT = 0.25


def _without_wall_time(rows):
    return sorted(({k: v for k, v in r.items() if k != "wall_time_s"} for r in rows),
                  key=lambda r: r["run_id"])


def test_a_sweep_on_ray_and_on_the_local_pool_gives_the_same_rows(ray_engine, tmp_path):
    specs = grid.make_grid_specs("stand", {"mpc.horizon": [5, 10],
                                           "mpc.w_theta": [[200, 200, 100]]},
                                 controllers=("proposed",), duration=SHORT, noise_seeds=(3,))
    assert len(specs) == 2 and len({s["run_id"] for s in specs}) == 2
    kw = {"row": grid.run_spec, "columns": grid.COLUMNS}
    on_ray = run_sweep(specs, tmp_path / "ray", executor=ray_engine, **kw)
    pool = make_engine("local", jobs=2)
    try:
        local = run_sweep(specs, tmp_path / "local", executor=pool, **kw)
    finally:
        pool.shutdown()
    assert {r["run_id"] for r in on_ray} == {s["run_id"] for s in specs}
    assert not any(r["error"] for r in on_ray), [r["error"] for r in on_ray]
    assert _without_wall_time(on_ray) == _without_wall_time(local)
    # The grid point is in the row and does change the run (horizon 5 vs 10).
    by_point = {(r["controller"], json.loads(r["point"])["mpc.horizon"]): r for r in on_ray}
    assert by_point[("proposed", 5)]["err_z_max"] != by_point[("proposed", 10)]["err_z_max"]


@pytest.mark.parametrize("engine, kw, message", [
    ("spark", {}, "--engine: unknown engine 'spark'; use one of local, ray"),
    ("local", {"jobs": 0}, "--jobs must be >= 1, got 0"),
    ("local", {"address": "auto"}, "--address is for --engine ray"),
])
def test_a_bad_engine_is_a_config_error_naming_the_option(engine, kw, message):
    with pytest.raises(ConfigError) as err:
        make_engine(engine, **kw)
    assert message in str(err.value)


def test_an_unreachable_ray_address_exits_2(tmp_path):
    pytest.importorskip("optuna", reason="the cluster extra: pip install -e '.[cluster]'")
    pytest.importorskip("ray", reason="the cluster extra: pip install -e '.[cluster]'")
    # A subprocess: a Ray session of this process would be reused in-process.
    proc = subprocess.run(
        [sys.executable, "-m", "drake_qmpc.cli", "tune", "stand", "--trials", "1",
         "--duration", "0.3", "--engine", "ray", "--address", "127.0.0.1:1",
         "--out", str(tmp_path / "t")], capture_output=True, text=True, timeout=120,
        check=False)
    assert proc.returncode == 2, proc.stderr
    assert "--address: no Ray cluster answers at 127.0.0.1:1" in proc.stderr
