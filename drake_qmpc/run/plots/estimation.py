"""The state estimate against the truth, one PNG per run (``estimation.png``).

Nine panels: base position x, y, z [m], linear velocity vx, vy, vz [m/s] and roll, pitch,
yaw [rad], the truth (the plant's state) solid, the estimate (``body_state``) dashed; the
same signals whose errors ``metrics.json`` reports as ``estimation_error``
(:func:`drake_qmpc.run.metrics.estimation_from_logs`). One run at a time, beside the
figures of :func:`drake_qmpc.run.plots.write_plots`; the same Agg-only Matplotlib use.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from drake_qmpc.core.so3 import wrap_angle
from drake_qmpc.run.logs import Logs, body_pose, select_columns
from drake_qmpc.run.metrics import ESTIMATED_COORDINATES

__all__ = ["plot_estimation"]



def plot_estimation(logs: Logs, path: Path, *, title: str = "") -> Path | None:
    """Write the estimate-vs-truth plot of one run to ``path``; None (nothing written) if
    the run logged no estimate or no truth."""
    if "body_state" not in logs or "plant_state" not in logs:
        return None
    keys = list(ESTIMATED_COORDINATES)
    t_est, est = select_columns(logs, "body_state", keys)
    t, p, rpy = body_pose(logs, "plant_state")
    _, v = select_columns(logs, "plant_state", ["vx", "vy", "vz"])
    truth = np.hstack([p, v, rpy])
    if not t.size or not t_est.size:
        return None
    est = est.copy()
    # Draw the estimate's angles next to the truth's (no wrapping jumps between them).
    truth[:, 6:9] = np.unwrap(truth[:, 6:9], axis=0)
    ref = np.column_stack([np.interp(t_est, t, truth[:, j]) for j in range(6, 9)])
    est[:, 6:9] = ref + wrap_angle(est[:, 6:9] - ref)
    fig = Figure(figsize=(12.0, 7.5))
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 3, sharex=True)
    for i, key in enumerate(keys):
        ax = axes[i % 3][i // 3]
        ax.plot(t, truth[:, i], "-", color="tab:blue", lw=1.2, label="truth")
        ax.plot(t_est, est[:, i], "--", color="tab:orange", lw=1.0, label="estimate")
        ax.set_ylabel(f"{key} [{ESTIMATED_COORDINATES[key]}]")
        ax.grid(True, alpha=0.3)
    for ax in axes[2]:
        ax.set_xlabel("t [s]")
    axes[0][0].legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path
