"""The estimate-vs-truth plot: written when both are logged, skipped otherwise."""

from drake_qmpc.run.plot_files import ESTIMATION_PLOT
from drake_qmpc.run.plots.estimation import plot_estimation
from tests.run.conftest import make_synthetic_logs


def test_plot_estimation_writes_a_png_only_with_an_estimate(tmp_path):
    logs = make_synthetic_logs()
    path = plot_estimation(logs, tmp_path / ESTIMATION_PLOT, title="synthetic")
    assert path == tmp_path / ESTIMATION_PLOT
    assert path.read_bytes()[:4] == b"\x89PNG"
    del logs["body_state"]
    assert plot_estimation(logs, tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()
