"""Plots of a run, in the style of the paper's Figs. 4-7.

Every function takes the logs of one or more controllers (``{controller: logs}``, each
``logs`` as :class:`drake_qmpc.diagram.SimulationResult` holds them: name ->
``{"t": (N,), "x": (N, n)}``) and writes one PNG. The reference is drawn dotted, the
controllers solid (proposed), dashed (convex) and dash-dotted (mit), as in Fig. 5; with a single controller the
reference is red and the realized curve blue, as in Fig. 4. The realized state is the true
state (the plant's base pose), the one whose errors ``metrics.json`` reports
(:func:`drake_qmpc.run.metrics.tracking_from_logs`); the paper plots "the realized
trajectories estimated by the robot's state estimator", which here is the same curve up to
the estimator's noise and delay (none by default).

Beside the paper's figures, the plots a researcher reads first: the gait diagram (planned
stance against the measured contact, per leg), commanded against actual velocity in the
heading frame, the tracking error of each axis (both controllers on the same axes, where a
3x difference shows), the measured contact forces beside the planned ones with the MPC's
bounds, and the solve times. Every plot against time shades the push windows and names a
fall in its legend.

Matplotlib is used through :class:`matplotlib.figure.Figure` and the Agg canvas only (no
``pyplot``), so importing this module changes no global backend and leaks no figures.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.core.metrics import TRACKING_UNITS, new_solve_rows, resample, tracking_errors
from drake_qmpc.core.so3 import wrap_angle
from drake_qmpc.run.logs import Logs, body_pose, select_columns

__all__ = [
    "CONTACT_THRESHOLD_N",
    "PLOT_FILES",
    "ForceBounds",
    "plot_attitude",
    "plot_contact_forces",
    "plot_gait",
    "plot_position",
    "plot_solve_times",
    "plot_tracking_errors",
    "plot_velocity",
    "plot_x_y_yaw",
    "plot_xy_plane",
    "push_windows_of",
    "solve_time_axis_limit",
    "stance_agreement",
    "write_plots",
]

#: Columns of the poses :func:`_reference` and :func:`_realized` return: [p (3), rpy (3)].
_COLUMN = {"x": 0, "y": 1, "z": 2, "roll": 3, "pitch": 4, "yaw": 5}
#: Fig. 5's colors of the three angles.
_ANGLE_COLOR = {"roll": "tab:red", "pitch": "tab:green", "yaw": "tab:blue"}
#: Line style of each controller (Fig. 5: convex dashed, proposed solid).
_STYLE = {"proposed": "-", "convex": "--", "mit": "-."}
#: Color of each controller when several share the axes.
_COLOR = {"proposed": "tab:blue", "convex": "tab:orange", "mit": "tab:green"}
#: A foot is in contact when the ground pushes it with more than this [N] (f_z measured).
CONTACT_THRESHOLD_N = 1.0
#: Push windows: (start, end) [s].
PushWindows = Sequence[tuple[float, float]]


@dataclass(frozen=True)
class ForceBounds:
    """The MPC's bounds on a stance foot's force (Eq. (5) and the f_z box)."""

    f_min: float  # [N]
    f_max: float  # [N]
    mu: float  # friction coefficient of the pyramid

#: File written by each plot of :func:`write_plots`.
PLOT_FILES = {
    "x_y_yaw": "x_y_yaw.png",
    "position": "position.png",
    "attitude": "attitude.png",
    "xy_plane": "xy_plane.png",
    "solve_times": "solve_times.png",
    "contact_forces": "contact_forces.png",
    "gait": "gait.png",
    "velocity": "velocity.png",
    "tracking_error": "tracking_error.png",
}


def _reference(runs: Mapping[str, Logs]) -> tuple[np.ndarray, np.ndarray]:
    """The longest logged reference (a run that fell stops early): t (N,), [p, rpy] (N, 6)."""
    logs = max(runs.values(), key=lambda lg: np.asarray(lg["body_reference"]["t"]).size)
    t, p, rpy = body_pose(logs, "body_reference")
    return t, np.hstack([p, rpy])


def _realized(logs: Logs, ref_t: np.ndarray, ref_x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """True body pose t (N,), [p, rpy] (N, 6), its yaw unwrapped along the reference's.

    The measured yaw is wrapped to [-pi, pi) while the reference's is continuous; drawing
    ``yaw_ref + wrap(yaw - yaw_ref)`` shows the true error without wrapping jumps.
    """
    t, p, rpy = body_pose(logs, "plant_state")
    x = np.hstack([p, rpy])
    if t.size:
        yaw_ref = np.interp(t, ref_t, ref_x[:, 5]) if ref_t.size else np.zeros_like(t)
        x[:, 5] = yaw_ref + wrap_angle(x[:, 5] - yaw_ref)
    return t, x


def _controller_color(controller: str, single: bool) -> str:
    """Fig. 4's blue for a lone run; with several controllers, one color each."""
    return "tab:blue" if single else _COLOR.get(controller, "tab:purple")


def _line_kwargs(controller: str, n_runs: int, color: str) -> dict:
    """Solid for a lone run; Fig. 5's solid (proposed) and dashed (convex) for both."""
    style = "-" if n_runs == 1 else _STYLE.get(controller, "-.")
    return {"color": color, "linestyle": style, "label": controller}


def _new_figure(rows: int, cols: int = 1, *, height: float = 2.2, width: float = 9.0):
    fig = Figure(figsize=(width, height * rows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False)
    return fig, axes


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=110)
    return path


def _mark_fall(ax, runs: Mapping[str, Logs], fall_times: Mapping[str, float | None]) -> None:
    """A black vertical line at each fall, named in the legend ("convex fell at 2.31 s")."""
    for controller, t_fall in fall_times.items():
        if t_fall is not None and controller in runs:
            ax.axvline(t_fall, color="black", linewidth=1.2, linestyle=_STYLE.get(controller, "-"),
                       label=f"{controller} FELL at {t_fall:.2f} s")


def push_windows_of(logs: Logs) -> list[tuple[float, float]]:
    """The windows [s] in which the logged push wrench (``push_wrench``) is not zero.

    The log is sampled (every 0.01 s): a window is widened by half a sample each side.
    Without the log (no pushes), none.
    """
    if "push_wrench" not in logs:
        return []
    t = np.asarray(logs["push_wrench"]["t"], dtype=float)
    w = np.asarray(logs["push_wrench"]["x"], dtype=float).reshape(t.size, -1)
    on = np.linalg.norm(w, axis=1) > 0.0
    if t.size < 2 or not on.any():
        return []
    half = 0.5 * float(np.median(np.diff(t)))
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    return [(float(t[a]) - half, float(t[b - 1]) + half) for a, b in zip(edges[::2], edges[1::2])]


def _shade_pushes(ax, windows: PushWindows) -> None:
    """Shade the push windows, named once in the legend."""
    for k, (t0, t1) in enumerate(windows):
        ax.axvspan(t0, t1, color="tab:purple", alpha=0.18, linewidth=0,
                   label="push" if k == 0 else None)


def _decorate(ax, runs, fall_times, pushes) -> None:
    _shade_pushes(ax, pushes or ())
    _mark_fall(ax, runs, fall_times or {})


def _pushes(runs: Mapping[str, Logs], pushes: PushWindows | None) -> PushWindows:
    """The given windows, else the logged ones; only those starting before the logs end."""
    if pushes is None:
        pushes = next((w for w in map(push_windows_of, runs.values()) if w), [])
    t_end = max((float(np.asarray(lg["plant_state"]["t"])[-1]) for lg in runs.values()
                 if "plant_state" in lg and np.asarray(lg["plant_state"]["t"]).size),
                default=np.inf)
    return [(float(a), float(b)) for a, b in pushes if a < t_end]


def _plot_coordinates(
    runs: Mapping[str, Logs],
    path: Path,
    coords: tuple[str, ...],
    title: str,
    *,
    angle_colors: bool,
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
) -> Path:
    ref_t, ref_x = _reference(runs)
    pushes = _pushes(runs, pushes)
    fig, axes = _new_figure(len(coords))
    single = len(runs) == 1
    for ax, name in zip(axes[:, 0], coords):
        j = _COLUMN[name]
        ref_color = _ANGLE_COLOR[name] if angle_colors else "tab:red"
        ref_y = ref_x[:, j]
        for controller, logs in runs.items():
            t, x = _realized(logs, ref_t, ref_x)
            color = _ANGLE_COLOR[name] if angle_colors else _controller_color(controller, single)
            ax.plot(t, x[:, j], linewidth=1.2, **_line_kwargs(controller, len(runs), color))
        ax.plot(ref_t, ref_y, color=ref_color, linestyle=":", linewidth=1.6, label="reference")
        _decorate(ax, runs, fall_times, pushes)
        ax.set_ylabel(f"{name} [{TRACKING_UNITS[name]}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=len(runs) + 2)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title)
    return _save(fig, path)


def plot_x_y_yaw(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
) -> Path:
    """Fig. 4: x, y and yaw of the body against the reference."""
    return _plot_coordinates(
        runs,
        path,
        ("x", "y", "yaw"),
        title or "x, y and yaw (cf. Fig. 4)",
        angle_colors=False,
        fall_times=fall_times,
        pushes=pushes,
    )


def plot_position(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
) -> Path:
    """Fig. 6 (upper): x, y, z of the body against the reference."""
    return _plot_coordinates(
        runs,
        path,
        ("x", "y", "z"),
        title or "position (cf. Fig. 6, upper)",
        angle_colors=False,
        fall_times=fall_times,
        pushes=pushes,
    )


def plot_attitude(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
) -> Path:
    """Figs. 5 and 6 (lower): roll (red), pitch (green), yaw (blue) against the reference."""
    return _plot_coordinates(
        runs,
        path,
        ("roll", "pitch", "yaw"),
        title or "attitude (cf. Figs. 5 and 6, lower)",
        angle_colors=True,
        fall_times=fall_times,
        pushes=pushes,
    )


def plot_xy_plane(runs: Mapping[str, Logs], path: Path, *, title: str = "") -> Path:
    """Fig. 7: the body's path in the x-y plane against the reference."""
    ref_t, ref_x = _reference(runs)
    fig = Figure(figsize=(6.5, 6.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    single = len(runs) == 1
    for controller, logs in runs.items():
        _, x = _realized(logs, ref_t, ref_x)
        color = _controller_color(controller, single)
        ax.plot(x[:, 0], x[:, 1], linewidth=1.2, **_line_kwargs(controller, len(runs), color))
        if x.shape[0]:
            ax.plot(x[-1, 0], x[-1, 1], marker="o", color=color, markersize=4)
    ax.plot(
        ref_x[:, 0], ref_x[:, 1], color="tab:red", linestyle=":", linewidth=1.6, label="reference"
    )
    if ref_x.shape[0]:
        ax.plot(ref_x[0, 0], ref_x[0, 1], marker="x", color="tab:red", label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or "path in the x-y plane (cf. Fig. 7)")
    return _save(fig, path)


def solve_time_axis_limit(solve_times_ms: Sequence[np.ndarray]) -> float:
    """Where the solve-time plots cut [ms]: 1.5 x the largest 99th percentile of the
    series (1 ms without any solve), so that a few outliers do not squash the rest."""
    tops = [1.5 * float(np.percentile(ms, 99)) for ms in solve_times_ms if np.size(ms)]
    return max(max(tops or [1.0]), 1e-3)


def plot_solve_times(runs: Mapping[str, Logs], path: Path, *, title: str = "") -> Path:
    """MPC QP solve times over time and their histogram, fallbacks marked.

    A few slow outliers (the first solve, an OS hiccup) would squash both panels: both are
    cut at 1.5 x the largest 99th percentile; the slower solves are drawn as triangles on
    the upper edge of the time panel and counted in the histogram's last bin, and a note
    gives their number and the slowest.
    """
    fig, axes = _new_figure(1, 2, height=3.2, width=11.0)
    ax_t, ax_h = axes[0]
    single = len(runs) == 1
    series = {}
    for controller, logs in runs.items():
        t, info = select_columns(logs, "solve_info", ["solve_time_s", "fallback", "n_solves"])
        new = new_solve_rows(info[:, 2])
        series[controller] = (t[new], info[new, 0] * 1e3, info[new, 1] > 0.5)
    top = solve_time_axis_limit([ms for _, ms, _ in series.values()])
    notes = []
    for controller, (t, ms, failed) in series.items():
        color = _controller_color(controller, single)
        label = (f"{controller} (mean {ms.mean():.2f} ms, p99 {np.percentile(ms, 99):.2f} ms)"
                 if ms.size else controller)
        inside = ms <= top
        ax_t.plot(t[inside], ms[inside], linestyle="none", marker=".", markersize=2,
                  color=color, label=label)
        if np.any(~inside):
            ax_t.plot(t[~inside], np.full(np.count_nonzero(~inside), top), linestyle="none",
                      marker="^", markersize=6, color=color, clip_on=False)
            k = int(np.argmax(ms))
            notes.append(f"{controller}: {np.count_nonzero(~inside)} solve(s) > {top:.2f} ms "
                         f"(max {ms[k]:.1f} ms at t = {t[k]:.2f} s)")
        if np.any(failed):
            ax_t.plot(t[failed], np.minimum(ms[failed], top), linestyle="none", marker="x",
                      color="black", label=f"{controller} fallback ({np.count_nonzero(failed)})")
    bins = np.linspace(0.0, top, 60)
    for controller, (_, ms, _) in series.items():
        color = _controller_color(controller, single)
        ax_h.hist(np.minimum(ms, bins[-1]), bins=bins, alpha=0.5, color=color, label=controller)
    ax_t.set_ylim(0.0, top)
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("solve time [ms]")
    ax_t.grid(True, alpha=0.3)
    ax_t.legend(fontsize=8, markerscale=4, loc="upper right", framealpha=0.9)
    if notes:
        ax_h.text(0.98, 0.80, "outliers (^ on the left, last bin here):\n" + "\n".join(notes),
                  transform=ax_h.transAxes, va="top", ha="right", fontsize=7.5,
                  bbox={"facecolor": "white", "alpha": 0.9, "edgecolor": "0.7"})
    # A log count axis: a lone slow solve stays visible beside thousands of fast ones.
    ax_h.set_yscale("log")
    ax_h.set_xlabel(f"solve time [ms] (slower than {bins[-1]:.2f} ms: in the last bin)")
    ax_h.set_ylabel("solves (log scale)")
    ax_h.grid(True, alpha=0.3)
    ax_h.legend(fontsize=8)
    fig.suptitle(title or "MPC QP solve times")
    return _save(fig, path)


def _forces(logs: Logs, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    """t (N,), forces (N, 4, 3) of a per-foot force log, or None if it was not logged."""
    if name not in logs:
        return None
    t = np.asarray(logs[name]["t"], dtype=float)
    f = np.asarray(logs[name]["x"], dtype=float).reshape(t.size, -1)
    if f.shape[1] != 3 * len(LEG_NAMES):
        return None
    return t, f.reshape(t.size, len(LEG_NAMES), 3)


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
    pushes = _pushes(runs, pushes)
    n_c = len(runs)
    fig, axes = _new_figure(4, n_c + 1, height=1.75, width=4.6 * n_c + 4.2)
    single = n_c == 1
    for col, (controller, logs) in enumerate(runs.items()):
        planned = _forces(logs, "contact_forces")
        measured = _forces(logs, "foot_forces")
        b = bounds.get(controller)
        color = _controller_color(controller, single)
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
            _decorate(ax, {controller: logs}, {controller: (fall_times or {}).get(controller)},
                      pushes)
            ax.set_ylabel(f"{leg} f_z [N]")
            ax.grid(True, alpha=0.3)
            if row == 0:
                ax.set_title(controller, fontsize=10)
    ax_col = axes[:, n_c]
    for controller, logs in runs.items():
        measured = _forces(logs, "foot_forces")
        if measured is None:
            continue
        t, f = measured
        color = _controller_color(controller, single)
        fn = f[:, :, 2]
        ratio = np.where(fn > CONTACT_THRESHOLD_N,
                         np.linalg.norm(f[:, :, :2], axis=2) / np.maximum(fn, 1e-9), np.nan)
        for row in range(len(LEG_NAMES)):
            ax_col[row].plot(t, ratio[:, row], color=color, linewidth=0.8,
                             linestyle=_STYLE.get(controller, "-") if not single else "-",
                             label=f"{controller} measured |f_t|/f_z")
    mus = sorted({b.mu for b in bounds.values()})
    for row, leg in enumerate(LEG_NAMES):
        ax = ax_col[row]
        for mu in mus:
            ax.axhline(mu, color="tab:red", linestyle="-.", linewidth=0.9,
                       label=f"mu {mu:g} (friction cone)")
        _shade_pushes(ax, pushes)
        ax.set_ylim(0.0, max([1.2 * m for m in mus] or [1.0]))
        ax.set_ylabel(f"{leg} |f_t|/f_z")
        ax.grid(True, alpha=0.3)
    ax_col[0].set_title("measured friction use (in contact)", fontsize=10)
    _figure_legend(fig, axes.ravel())
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title or "contact forces: planned (MPC) and measured (plant)")
    return _save(fig, path)


def _figure_legend(fig, axes) -> None:
    """One legend below the figure for the labels of all ``axes`` (each label once)."""
    handles: dict = {}
    for ax in axes:
        for h, n in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(n, h)
    if handles:
        fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                   fontsize=8, ncol=min(len(handles), 8))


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
    forces = _forces(logs, "foot_forces")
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
    pushes = _pushes(runs, pushes)
    window = _gait_window(runs)
    n_c = len(runs)
    cols = 1 if window is None else 2
    fig, axes = _new_figure(n_c, cols, height=1.9, width=13.0 if cols == 2 else 10.0)
    single = n_c == 1
    for row, (controller, logs) in enumerate(runs.items()):
        planned, measured = _stance_logs(logs)
        shares = stance_agreement(logs)
        color = _controller_color(controller, single)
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
            _decorate(ax, {controller: logs}, {controller: (fall_times or {}).get(controller)},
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
    _figure_legend(fig, axes[:, 0])
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title or "gait diagram")
    return _save(fig, path)


def _heading_velocity(t: np.ndarray, v_W: np.ndarray, yaw: np.ndarray, yaw_rate: np.ndarray):
    """[v_x, v_y] in the heading frame (the world rotated by the yaw) and the yaw rate."""
    c, s_ = np.cos(yaw), np.sin(yaw)
    return np.column_stack([c * v_W[:, 0] + s_ * v_W[:, 1], -s_ * v_W[:, 0] + c * v_W[:, 1],
                            yaw_rate])


def _smooth(t: np.ndarray, y: np.ndarray, window: float) -> np.ndarray:
    """Centered moving average over ``window`` [s] (a gait cycle's oscillation removed)."""
    if t.size < 3:
        return y
    n = max(1, round(window / float(np.median(np.diff(t)))))
    if n <= 1:
        return y
    kernel = np.ones(n) / n
    pad = n // 2
    out = np.empty_like(y)
    for j in range(y.shape[1]):
        padded = np.pad(y[:, j], (pad, n - 1 - pad), mode="edge")
        out[:, j] = np.convolve(padded, kernel, mode="valid")
    return out


#: Axes of the velocity plot: label, unit.
_VELOCITY_AXES = (("v_x", "m/s"), ("v_y", "m/s"), ("yaw rate", "rad/s"))


def _command_velocity(runs: Mapping[str, Logs]) -> tuple[np.ndarray, np.ndarray] | None:
    """The ``command`` log ([v_x, v_y, yaw rate, ...] in the heading frame, as the robot was
    asked), if a run has one: t (N,), (N, 3)."""
    for logs in runs.values():
        if "command" in logs and np.asarray(logs["command"]["t"]).size:
            t = np.asarray(logs["command"]["t"], dtype=float)
            x = np.asarray(logs["command"]["x"], dtype=float).reshape(t.size, -1)
            return t, x[:, 0:3]
    return None


def _reference_velocity(runs: Mapping[str, Logs]) -> tuple[np.ndarray, np.ndarray]:
    """The body reference's [v_x, v_y, yaw rate] in its heading frame: t (N,), (N, 3)."""
    logs = max(runs.values(), key=lambda lg: np.asarray(lg["body_reference"]["t"]).size)
    t, ref = select_columns(logs, "body_reference", ["vx", "vy", "yaw", "wz"])
    return t, _heading_velocity(t, ref[:, 0:2], ref[:, 2], ref[:, 3])


def plot_velocity(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
    smoothing: float = 0.25,
) -> Path:
    """Commanded (the ``command`` log, when there is one, and the body reference, which is the
    command after its acceleration limits and smoothing) against actual velocity: v_x, v_y
    in the heading frame and the yaw rate, of the true state. The actual velocity is drawn
    raw (thin) and averaged over ``smoothing`` [s] (thick), the stride's oscillation
    removed."""
    pushes = _pushes(runs, pushes)
    command = _command_velocity(runs)
    ref_t, ref_v = _reference_velocity(runs)
    # With a command, the reference is the command after its limits and smoothing.
    kind = "commanded" if command is not None else "reference"
    fig, axes = _new_figure(3, height=2.0)
    single = len(runs) == 1
    for controller, logs in runs.items():
        t, x = select_columns(logs, "plant_state", ["vx", "vy", "wz"])
        _, _, rpy = body_pose(logs, "plant_state")
        vel = _heading_velocity(t, x[:, 0:2], rpy[:, 2], x[:, 2])
        smooth = _smooth(t, vel, smoothing)
        color = _controller_color(controller, single)
        for j, ax in enumerate(axes[:, 0]):
            ax.plot(t, vel[:, j], color=color, linewidth=0.5, alpha=0.35)
            ax.plot(t, smooth[:, j], linewidth=1.4,
                    **_line_kwargs(controller, len(runs), color))
    for j, ax in enumerate(axes[:, 0]):
        name, unit = _VELOCITY_AXES[j]
        if command is not None:
            ax.step(command[0], command[1][:, j], where="post", color="black",
                    linestyle="--", linewidth=1.0, label="command (as asked)")
        ax.plot(ref_t, ref_v[:, j], color="tab:red", linestyle=":", linewidth=1.8,
                label="reference (command after its limits)" if command is not None
                else "reference")
        _decorate(ax, runs, fall_times, pushes)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=len(runs) + 3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title or f"{kind} against actual velocity (heading frame; thick: "
                          f"{smoothing:g} s average)")
    return _save(fig, path)


def plot_tracking_errors(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
) -> Path:
    """The tracking error of each axis against time (true state - reference, angles
    wrapped), every controller on the same axes; the legend gives each one's mean and
    maximum absolute error, as ``metrics.json`` reports them."""
    pushes = _pushes(runs, pushes)
    ref_t, ref_x = _reference(runs)
    fig, axes = _new_figure(3, 2, height=2.1, width=13.0)
    single = len(runs) == 1
    names = ("x", "y", "z", "roll", "pitch", "yaw")
    for controller, logs in runs.items():
        t, x = _realized(logs, ref_t, ref_x)
        if not t.size or not ref_t.size:
            continue
        ref = resample(t, ref_t, ref_x)
        err = x - ref
        err[:, 3:6] = wrap_angle(err[:, 3:6])
        stats = tracking_errors(t, x[:, 0:3], x[:, 3:6], ref[:, 0:3], ref[:, 3:6])
        color = _controller_color(controller, single)
        for j, name in enumerate(names):
            ax = axes[j % 3, j // 3]
            scale, unit = (1e3, "mm") if j < 3 else (180.0 / np.pi, "deg")
            kw = _line_kwargs(controller, len(runs), color)
            kw["label"] = (f"{controller}: mean |e| {scale * stats[name]['mean']:.3g}, "
                           f"max {scale * stats[name]['max']:.3g} {unit}")
            ax.plot(t, scale * err[:, j], linewidth=1.0, **kw)
    for j, name in enumerate(names):
        ax = axes[j % 3, j // 3]
        ax.axhline(0.0, color="0.5", linewidth=0.6)
        _decorate(ax, runs, fall_times, pushes)
        ax.set_ylabel(f"{name} error [{'mm' if j < 3 else 'deg'}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7.5)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title or "tracking error (true state - reference)")
    return _save(fig, path)


def _travels_in_plane(runs: Mapping[str, Logs], threshold: float = 0.1) -> bool:
    """Whether the reference moves at least ``threshold`` [m] along both x and y."""
    _, ref_x = _reference(runs)
    if ref_x.shape[0] == 0:
        return False
    extent = ref_x[:, :2].max(axis=0) - ref_x[:, :2].min(axis=0)
    return bool(np.all(extent >= threshold))


def write_plots(
    runs: Mapping[str, Logs],
    folder: Path,
    *,
    scenario: str,
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
    bounds: Mapping[str, ForceBounds] | None = None,
) -> list[Path]:
    """Write every plot of the run(s) into ``folder``.

    The x-y plane (Fig. 7) is drawn only when the reference travels in both x and y (the
    circle, the straight trot with its turns gives no y motion and is skipped).

    Args:
        runs: controller -> logs; one controller, or several on the same axes.
        folder: existing output folder.
        scenario: scenario name, for the titles.
        fall_times: controller -> fall time [s] or None, marked by a vertical line named in
            the legend.
        pushes: the push windows (start, end) [s] to shade; by default read from the
            ``push_wrench`` log.
        bounds: controller -> the MPC's force bounds, drawn on the contact forces.

    Returns:
        The written files.
    """
    folder = Path(folder)
    label = f"{scenario}: {' vs '.join(runs)}"
    pushes = _pushes(runs, pushes)
    kw = {"fall_times": fall_times, "pushes": pushes}
    paths = [
        plot_x_y_yaw(runs, folder / PLOT_FILES["x_y_yaw"],
                     title=f"{label} - x, y, yaw (cf. Fig. 4)", **kw),
        plot_position(runs, folder / PLOT_FILES["position"],
                      title=f"{label} - position (cf. Fig. 6)", **kw),
        plot_attitude(runs, folder / PLOT_FILES["attitude"],
                      title=f"{label} - attitude (cf. Figs. 5, 6)", **kw),
        plot_tracking_errors(runs, folder / PLOT_FILES["tracking_error"],
                             title=f"{label} - tracking error (true state - reference)", **kw),
    ]
    if _travels_in_plane(runs):
        paths.append(
            plot_xy_plane(
                runs, folder / PLOT_FILES["xy_plane"], title=f"{label} - x-y plane (cf. Fig. 7)"
            )
        )
    paths.append(
        plot_solve_times(
            runs, folder / PLOT_FILES["solve_times"], title=f"{label} - MPC solve times"
        )
    )
    paths.append(plot_contact_forces(
        runs, folder / PLOT_FILES["contact_forces"], bounds=bounds,
        title=f"{label} - contact forces: planned (MPC) and measured (plant)", **kw))
    paths.append(plot_gait(runs, folder / PLOT_FILES["gait"], title=f"{label} - gait diagram",
                           **kw))
    kind = "commanded" if any("command" in lg for lg in runs.values()) else "reference"
    paths.append(plot_velocity(runs, folder / PLOT_FILES["velocity"],
                               title=f"{label} - {kind} against actual velocity "
                                     "(heading frame)", **kw))
    return paths
