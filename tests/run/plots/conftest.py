"""Shared helpers of the plot tests: synthetic logs with contacts, a plan and a push."""

import numpy as np

from drake_qmpc.run.plots.common import CONTACT_THRESHOLD_N


def with_contacts(logs: dict) -> dict:
    """Add measured foot forces (every 0.01 s over [0, 1] s): FL lifts off in [0.5, 0.7)
    while its plan keeps it in stance; the others agree with their plan (all stance)."""
    t = np.round(np.arange(0.0, 1.0 + 1e-9, 0.01), 6)
    f = np.zeros((t.size, 12))
    f[:, 2::3] = 30.0
    f[(t >= 0.5) & (t < 0.7), 2] = 0.2 * CONTACT_THRESHOLD_N
    logs["foot_forces"] = {"t": t, "x": f}
    # A plan that covers [0.01, 1] s: all four feet in stance, solved every 0.01 s.
    info = np.zeros((t.size, 10))
    info[:, 0] = 0.5e-3
    info[:, 4] = np.arange(t.size)  # n_solves: 0 before the first solve at t = 0
    info[:, 6:10] = 1.0
    logs["solve_info"] = {"t": t, "x": info}
    logs["contact_forces"] = {"t": t, "x": f.copy()}
    wrench = np.zeros((t.size, 6))
    wrench[(t >= 0.30 - 1e-9) & (t < 0.40 - 1e-9), 4] = 50.0  # f_y push, 0.1 s
    logs["push_wrench"] = {"t": t, "x": wrench}
    return logs
