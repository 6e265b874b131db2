"""The solve-time plot's cut."""

import numpy as np

from drake_qmpc.run.plots.solver import solve_time_axis_limit


def test_solve_time_cut_ignores_one_outlier():
    rng = np.random.default_rng(0)
    ms = 0.5 + 0.05 * rng.random(1000)
    ms[10] = 80.0  # one slow first solve
    top = solve_time_axis_limit([ms])
    assert 0.55 < top < 1.0
    assert np.count_nonzero(ms > top) == 1
    assert solve_time_axis_limit([]) == 1.0
