"""The gait diagram: the MPC's planned stance against the measured contact, per leg."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.run.logs import Logs, select_columns
from drake_qmpc.run.plots.common import (
    CONTACT_THRESHOLD_N,
    PushWindows,
    controller_color,
    decorate,
    figure_legend,
    new_figure,
    per_foot_forces,
    pushes_to_draw,
    save_figure,
)

__all__ = ["plot_gait", "stance_agreement"]


def _intervals(t: np.ndarray, on: np.ndarray) -> list[tuple[float, float]]:
    """(start, width) of the runs of True in ``on`` sampled at ``t`` (each sample holding
    until the next)."""
    if t.size == 0:
        return []
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.01
    ends = np.append(t[1:], t[-1] + dt)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    return [(float(t[a]), float(ends[b - 1] - t[a])) for a, b in zip(edges[::2], edges[1::2])]


def _stance_logs(logs: Logs):
    """(t, planned stance (N, 4) bool) from the MPC's solve_info, and (t, measured contact
    (N, 4) bool) from the plant's foot forces (None where not logged)."""
    planned = measured = None
    if "solve_info" in logs:
        t, st = select_columns(logs, "solve_info", [f"stance_{leg}" for leg in LEG_NAMES])
        _, n = select_columns(logs, "solve_info", ["n_solves"])
        keep = n[:, 0] > 0  # before the first solve the flags are zeros, not a plan
        planned = (t[keep], st[keep] > 0.5)
    forces = per_foot_forces(logs, "foot_forces")
    if forces is not None:
        measured = (forces[0], forces[1][:, :, 2] > CONTACT_THRESHOLD_N)
    return planned, measured


def stance_agreement(logs: Logs) -> np.ndarray | None:
    """Per leg (FL, FR, RL, RR), the share of the time the measured contact (f_z above
    :data:`CONTACT_THRESHOLD_N`) agreed with the MPC's planned stance, over the time the
    plan covers (the plan held from one solve to the next). None without both logs."""
    planned, measured = _stance_logs(logs)
    if planned is None or measured is None or planned[0].size == 0 or measured[0].size == 0:
        return None
    t_p, st = planned
    t_m, contact = measured
    k = np.searchsorted(t_p, t_m, side="right") - 1  # the plan in force at each sample
    ok = k >= 0
    if not ok.any():
        return None
    return np.mean(st[k[ok]] == contact[ok], axis=0)


def _gait_window(runs: Mapping[str, Logs], span: float = 2.0) -> tuple[float, float] | None:
    """A ``span`` [s] window to zoom on (where the plan switches most), or None when the
    run is short enough to read whole."""
    t_end = max((float(np.asarray(lg["solve_info"]["t"])[-1]) for lg in runs.values()
                 if "solve_info" in lg and np.asarray(lg["solve_info"]["t"]).size), default=0.0)
    if t_end <= 2.0 * span:
        return None
    best, best_n = (t_end - span) / 2.0, -1
    for logs in runs.values():
        planned, _ = _stance_logs(logs)
        if planned is None or planned[0].size < 2:
            continue
        t, st = planned
        switches = t[1:][np.any(st[1:] != st[:-1], axis=1)]
        for t0 in np.arange(0.0, t_end - span + 1e-9, span / 4):
            n = int(np.count_nonzero((switches >= t0) & (switches < t0 + span)))
            if n > best_n:
                best, best_n = float(t0), n
    return best, best + span


def plot_gait(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
) -> Path:
    """The gait diagram: per leg, the MPC's planned stance (light bar) over the measured
    contact (dark bar: the ground pushes the foot with more than
    :data:`CONTACT_THRESHOLD_N`), per controller. The label of each leg gives the share of
    the time the measured contact agreed with the plan. A run longer than 4 s gets a
    second panel zoomed on 2 s where the plan switches most.
    """
    pushes = pushes_to_draw(runs, pushes)
    window = _gait_window(runs)
    n_c = len(runs)
    cols = 1 if window is None else 2
    fig, axes = new_figure(n_c, cols, height=1.9, width=13.0 if cols == 2 else 10.0)
    single = n_c == 1
    for row, (controller, logs) in enumerate(runs.items()):
        planned, measured = _stance_logs(logs)
        shares = stance_agreement(logs)
        color = controller_color(controller, single)
        labels = []
        for leg_i, leg in enumerate(LEG_NAMES):
            y = len(LEG_NAMES) - 1 - leg_i
            agree = "" if shares is None else f" ({100 * shares[leg_i]:.0f}%)"
            labels.append((y, f"{leg}{agree}"))
            for col in range(cols):
                ax = axes[row, col]
                if planned is not None:
                    ax.broken_barh(_intervals(planned[0], planned[1][:, leg_i]), (y + 0.02, 0.42),
                                   facecolors=color, alpha=0.35,
                                   label="planned stance" if leg_i == 0 else None)
                if measured is not None:
                    ax.broken_barh(_intervals(measured[0], measured[1][:, leg_i]),
                                   (y - 0.44, 0.42), facecolors="0.15",
                                   label="measured contact" if leg_i == 0 else None)
        for col in range(cols):
            ax = axes[row, col]
            decorate(ax, {controller: logs}, {controller: (fall_times or {}).get(controller)},
                      pushes)
            ax.set_yticks([y for y, _ in labels], [lab for _, lab in labels], fontsize=8)
            ax.set_ylim(-0.6, len(LEG_NAMES) - 0.4)
            ax.grid(True, axis="x", alpha=0.3)
            if col == 1:
                ax.set_xlim(*window)
                ax.set_title(f"{controller}: zoom {window[0]:.1f}-{window[1]:.1f} s", fontsize=9)
            else:
                ax.set_title(f"{controller}: top planned, bottom measured "
                             "(% of the time they agree)", fontsize=9)
    figure_legend(fig, axes[:, 0])
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title or "gait diagram")
    return save_figure(fig, path)
