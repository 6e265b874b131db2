"""The push windows read from the logs."""

import pytest

from drake_qmpc.run.plots.common import push_windows_of
from tests.run.conftest import make_synthetic_logs
from tests.run.plots.conftest import with_contacts


def test_push_windows_from_the_wrench_log():
    logs = with_contacts(make_synthetic_logs())
    (window,) = push_windows_of(logs)
    # Samples 0.30 ... 0.39 are on; each holds half a sample either side.
    assert window == pytest.approx((0.295, 0.395))
    assert push_windows_of(make_synthetic_logs()) == []


def test_mode_changes_are_read_from_the_mode_log_and_drawn():
    import numpy as np

    from drake_qmpc.core.modes import DAMPING, ESTOP, LOCOMOTION, START
    from drake_qmpc.run.plots.common import mark_modes, mode_changes_of, new_figure

    t = np.arange(5) * 0.01
    x = np.array([[LOCOMOTION, START, 0]] * 2 + [[DAMPING, ESTOP, 0.02]] * 3, dtype=float)
    logs = {"mode": {"t": t, "x": x}}
    assert mode_changes_of(logs) == [(0.02, "damping", "e-stop")]
    assert mode_changes_of({}) == []
    fig, axes = new_figure(1)
    ax = axes[0, 0]
    mark_modes(ax, {"proposed": logs})
    assert [txt.get_text().strip() for txt in ax.texts] == ["damping (e-stop)"]
