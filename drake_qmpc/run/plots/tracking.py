"""The paper's Figs. 4-7: the body's coordinates and path against the reference, and the
tracking error of each axis.

The reference is drawn dotted, the controllers solid (proposed), dashed (convex) and
dash-dotted (mit), as in Fig. 5; with a single controller the reference is red and the
realized curve blue, as in Fig. 4. The realized state is the true state (the plant's base
pose), the one whose errors ``metrics.json`` reports
(:func:`drake_qmpc.run.metrics.tracking_from_logs`); the paper plots "the realized
trajectories estimated by the robot's state estimator", which here is the same curve up to
the estimator's noise and delay (none by default).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from drake_qmpc.core.metrics import TRACKING_UNITS, resample, tracking_errors
from drake_qmpc.core.so3 import wrap_angle
from drake_qmpc.run.logs import Logs, body_pose
from drake_qmpc.run.plots.common import (
    PushWindows,
    controller_color,
    decorate,
    line_kwargs,
    new_figure,
    pushes_to_draw,
    save_figure,
)

__all__ = [
    "plot_attitude",
    "plot_position",
    "plot_tracking_errors",
    "plot_x_y_yaw",
    "plot_xy_plane",
    "travels_in_plane",
]

#: Columns of the poses :func:`_reference` and :func:`_realized` return: [p (3), rpy (3)].
_COLUMN = {"x": 0, "y": 1, "z": 2, "roll": 3, "pitch": 4, "yaw": 5}
#: Fig. 5's colors of the three angles.
_ANGLE_COLOR = {"roll": "tab:red", "pitch": "tab:green", "yaw": "tab:blue"}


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
    pushes = pushes_to_draw(runs, pushes)
    fig, axes = new_figure(len(coords))
    single = len(runs) == 1
    for ax, name in zip(axes[:, 0], coords):
        j = _COLUMN[name]
        ref_color = _ANGLE_COLOR[name] if angle_colors else "tab:red"
        ref_y = ref_x[:, j]
        for controller, logs in runs.items():
            t, x = _realized(logs, ref_t, ref_x)
            color = _ANGLE_COLOR[name] if angle_colors else controller_color(controller, single)
            ax.plot(t, x[:, j], linewidth=1.2, **line_kwargs(controller, len(runs), color))
        ax.plot(ref_t, ref_y, color=ref_color, linestyle=":", linewidth=1.6, label="reference")
        decorate(ax, runs, fall_times, pushes)
        ax.set_ylabel(f"{name} [{TRACKING_UNITS[name]}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=len(runs) + 2)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title)
    return save_figure(fig, path)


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
        color = controller_color(controller, single)
        ax.plot(x[:, 0], x[:, 1], linewidth=1.2, **line_kwargs(controller, len(runs), color))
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
    return save_figure(fig, path)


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
    pushes = pushes_to_draw(runs, pushes)
    ref_t, ref_x = _reference(runs)
    fig, axes = new_figure(3, 2, height=2.1, width=13.0)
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
        color = controller_color(controller, single)
        for j, name in enumerate(names):
            ax = axes[j % 3, j // 3]
            scale, unit = (1e3, "mm") if j < 3 else (180.0 / np.pi, "deg")
            kw = line_kwargs(controller, len(runs), color)
            kw["label"] = (f"{controller}: mean |e| {scale * stats[name]['mean']:.3g}, "
                           f"max {scale * stats[name]['max']:.3g} {unit}")
            ax.plot(t, scale * err[:, j], linewidth=1.0, **kw)
    for j, name in enumerate(names):
        ax = axes[j % 3, j // 3]
        ax.axhline(0.0, color="0.5", linewidth=0.6)
        decorate(ax, runs, fall_times, pushes)
        ax.set_ylabel(f"{name} error [{'mm' if j < 3 else 'deg'}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7.5)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title or "tracking error (true state - reference)")
    return save_figure(fig, path)


def travels_in_plane(runs: Mapping[str, Logs], threshold: float = 0.1) -> bool:
    """Whether the reference moves at least ``threshold`` [m] along both x and y."""
    _, ref_x = _reference(runs)
    if ref_x.shape[0] == 0:
        return False
    extent = ref_x[:, :2].max(axis=0) - ref_x[:, :2].min(axis=0)
    return bool(np.all(extent >= threshold))
