"""The contact forces: the MPC's plan beside the measured force, with the MPC's bounds and
the friction coefficient."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.run.logs import Logs
from drake_qmpc.run.plots.common import (
    CONTACT_THRESHOLD_N,
    STYLE,
    PushWindows,
    controller_color,
    decorate,
    figure_legend,
    new_figure,
    per_foot_forces,
    pushes_to_draw,
    save_figure,
    shade_pushes,
)

__all__ = ["ForceBounds", "plot_contact_forces"]


@dataclass(frozen=True)
class ForceBounds:
    """The MPC's bounds on a stance foot's force (Eq. (5) and the f_z box)."""

    f_min: float  # [N]
    f_max: float  # [N]
    mu: float  # friction coefficient of the pyramid


def plot_contact_forces(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    bounds: Mapping[str, ForceBounds] | None = None,
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
) -> Path:
    """The contact forces of the four feet: the MPC's plan f_0 beside the measured force.

    One row per leg, one column of f_z per controller (planned in the controller's color,
    measured in black, the bounds f_min and f_max dashed), and a last column of the
    measured tangential-to-normal ratio |f_t| / f_z of every controller against the friction
    coefficient mu (above it the foot slips; the MPC keeps its plan inside the pyramid
    |f_x|, |f_y| <= mu f_z / sqrt(2), Eq. (5)).

    Args:
        bounds: controller -> the MPC's bounds (drawn when given).
    """
    bounds = bounds or {}
    pushes = pushes_to_draw(runs, pushes)
    n_c = len(runs)
    fig, axes = new_figure(4, n_c + 1, height=1.75, width=4.6 * n_c + 4.2)
    single = n_c == 1
    for col, (controller, logs) in enumerate(runs.items()):
        planned = per_foot_forces(logs, "contact_forces")
        measured = per_foot_forces(logs, "foot_forces")
        b = bounds.get(controller)
        color = controller_color(controller, single)
        for row, leg in enumerate(LEG_NAMES):
            ax = axes[row, col]
            if planned is not None:
                ax.plot(planned[0], planned[1][:, row, 2], color=color, linewidth=2.2,
                        alpha=0.6, label=f"{controller} planned (MPC f_0)")
            if measured is not None:
                ax.plot(measured[0], measured[1][:, row, 2], color="black", linewidth=0.6,
                        label="measured (plant)")
            if b is not None:
                ax.axhline(b.f_max, color="tab:red", linestyle="--", linewidth=0.9,
                           label=f"f_max {b.f_max:g} N")
                ax.axhline(b.f_min, color="tab:red", linestyle=":", linewidth=0.9,
                           label=f"f_min {b.f_min:g} N")
            decorate(ax, {controller: logs}, {controller: (fall_times or {}).get(controller)},
                      pushes)
            ax.set_ylabel(f"{leg} f_z [N]")
            ax.grid(True, alpha=0.3)
            if row == 0:
                ax.set_title(controller, fontsize=10)
    ax_col = axes[:, n_c]
    for controller, logs in runs.items():
        measured = per_foot_forces(logs, "foot_forces")
        if measured is None:
            continue
        t, f = measured
        color = controller_color(controller, single)
        fn = f[:, :, 2]
        ratio = np.where(fn > CONTACT_THRESHOLD_N,
                         np.linalg.norm(f[:, :, :2], axis=2) / np.maximum(fn, 1e-9), np.nan)
        for row in range(len(LEG_NAMES)):
            ax_col[row].plot(t, ratio[:, row], color=color, linewidth=0.8,
                             linestyle=STYLE.get(controller, "-") if not single else "-",
                             label=f"{controller} measured |f_t|/f_z")
    mus = sorted({b.mu for b in bounds.values()})
    for row, leg in enumerate(LEG_NAMES):
        ax = ax_col[row]
        for mu in mus:
            ax.axhline(mu, color="tab:red", linestyle="-.", linewidth=0.9,
                       label=f"mu {mu:g} (friction cone)")
        shade_pushes(ax, pushes)
        ax.set_ylim(0.0, max([1.2 * m for m in mus] or [1.0]))
        ax.set_ylabel(f"{leg} |f_t|/f_z")
        ax.grid(True, alpha=0.3)
    ax_col[0].set_title("measured friction use (in contact)", fontsize=10)
    figure_legend(fig, axes.ravel())
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title or "contact forces: planned (MPC) and measured (plant)")
    return save_figure(fig, path)
