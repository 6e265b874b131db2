"""Every plot of a run written."""

from drake_qmpc.run.plot_files import PLOT_FILES
from drake_qmpc.run.plots import write_plots
from drake_qmpc.run.plots.forces import ForceBounds
from tests.run.conftest import make_synthetic_logs
from tests.run.plots.conftest import with_contacts


def test_write_plots_writes_every_plot(tmp_path):
    controllers = ("proposed", "convex")
    runs = {c: with_contacts(make_synthetic_logs()) for c in controllers}
    paths = write_plots(runs, tmp_path, scenario="synthetic",
                        fall_times={controllers[-1]: 0.8},
                        bounds={c: ForceBounds(1.0, 160.0, 0.5) for c in controllers})
    names = {p.name for p in paths}
    for key in ("gait", "velocity", "tracking_error", "contact_forces", "solve_times"):
        assert PLOT_FILES[key] in names
        assert (tmp_path / PLOT_FILES[key]).read_bytes()[:4] == b"\x89PNG"
