"""Plots of a run, in the style of the paper's Figs. 4-7.

Every function takes the logs of one or more controllers (``{controller: logs}``, each
``logs`` as :class:`drake_qmpc.diagram.SimulationResult` holds them: name ->
``{"t": (N,), "x": (N, n)}``) and writes one PNG. The reference is drawn dotted, the
controllers solid (proposed) and dashed (convex), as in Fig. 5; with a single controller the
reference is red and the realized curve blue, as in Fig. 4. The realized state is the true
state (the plant's base pose), the one whose errors ``metrics.json`` reports
(:func:`drake_qmpc.run.metrics.tracking_from_logs`); the paper plots "the realized
trajectories estimated by the robot's state estimator", which here is the same curve up to
the estimator's noise and delay (none by default).

Matplotlib is used through :class:`matplotlib.figure.Figure` and the Agg canvas only (no
``pyplot``), so importing this module changes no global backend and leaks no figures.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.core.metrics import TRACKING_UNITS, new_solve_rows
from drake_qmpc.core.so3 import wrap_angle
from drake_qmpc.run.logs import Logs, body_pose, select_columns

__all__ = [
    "PLOT_FILES",
    "plot_attitude",
    "plot_contact_forces",
    "plot_position",
    "plot_solve_times",
    "plot_x_y_yaw",
    "plot_xy_plane",
    "write_plots",
]

#: Columns of the poses :func:`_reference` and :func:`_realized` return: [p (3), rpy (3)].
_COLUMN = {"x": 0, "y": 1, "z": 2, "roll": 3, "pitch": 4, "yaw": 5}
#: Fig. 5's colors of the three angles.
_ANGLE_COLOR = {"roll": "tab:red", "pitch": "tab:green", "yaw": "tab:blue"}
#: Line style of each controller (Fig. 5: convex dashed, proposed solid).
_STYLE = {"proposed": "-", "convex": "--"}

#: File written by each plot of :func:`write_plots`.
PLOT_FILES = {
    "x_y_yaw": "x_y_yaw.png",
    "position": "position.png",
    "attitude": "attitude.png",
    "xy_plane": "xy_plane.png",
    "solve_times": "solve_times.png",
    "contact_forces": "contact_forces_z.png",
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
    """Fig. 4's blue for a lone run; with both controllers, orange tells convex apart."""
    return "tab:blue" if single or controller == "proposed" else "tab:orange"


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
    for controller, t_fall in fall_times.items():
        if t_fall is not None and controller in runs:
            ax.axvline(t_fall, color="black", linewidth=0.8, linestyle=_STYLE.get(controller, "-"))


def _plot_coordinates(
    runs: Mapping[str, Logs],
    path: Path,
    coords: tuple[str, ...],
    title: str,
    *,
    angle_colors: bool,
    fall_times: Mapping[str, float | None] | None = None,
) -> Path:
    ref_t, ref_x = _reference(runs)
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
        _mark_fall(ax, runs, fall_times or {})
        ax.set_ylabel(f"{name} [{TRACKING_UNITS[name]}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=len(runs) + 1)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title)
    return _save(fig, path)


def plot_x_y_yaw(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    fall_times: Mapping[str, float | None] | None = None,
) -> Path:
    """Fig. 4: x, y and yaw of the body against the reference."""
    return _plot_coordinates(
        runs,
        path,
        ("x", "y", "yaw"),
        title or "x, y and yaw (cf. Fig. 4)",
        angle_colors=False,
        fall_times=fall_times,
    )


def plot_position(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    fall_times: Mapping[str, float | None] | None = None,
) -> Path:
    """Fig. 6 (upper): x, y, z of the body against the reference."""
    return _plot_coordinates(
        runs,
        path,
        ("x", "y", "z"),
        title or "position (cf. Fig. 6, upper)",
        angle_colors=False,
        fall_times=fall_times,
    )


def plot_attitude(
    runs: Mapping[str, Logs],
    path: Path,
    *,
    title: str = "",
    fall_times: Mapping[str, float | None] | None = None,
) -> Path:
    """Figs. 5 and 6 (lower): roll (red), pitch (green), yaw (blue) against the reference."""
    return _plot_coordinates(
        runs,
        path,
        ("roll", "pitch", "yaw"),
        title or "attitude (cf. Figs. 5 and 6, lower)",
        angle_colors=True,
        fall_times=fall_times,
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


def plot_solve_times(runs: Mapping[str, Logs], path: Path, *, title: str = "") -> Path:
    """MPC QP solve times over time and their histogram, fallbacks marked."""
    fig, axes = _new_figure(1, 2, height=3.2, width=11.0)
    ax_t, ax_h = axes[0]
    all_ms = []
    for controller, logs in runs.items():
        t, info = select_columns(logs, "solve_info", ["solve_time_s", "fallback", "n_solves"])
        new = new_solve_rows(info[:, 2])
        ms = info[new, 0] * 1e3
        all_ms.append(ms)
        color = _controller_color(controller, len(runs) == 1)
        ax_t.plot(
            t[new],
            ms,
            linestyle="none",
            marker=".",
            markersize=2,
            color=color,
            label=f"{controller} (mean {ms.mean():.2f} ms)" if ms.size else controller,
        )
        failed = new & (info[:, 1] > 0.5)
        if np.any(failed):
            ax_t.plot(
                t[failed],
                info[failed, 0] * 1e3,
                linestyle="none",
                marker="x",
                color="black",
                label=f"{controller} fallback",
            )
    # A few slow outliers (first solves, OS hiccups) would squash the histogram: cut it at
    # 1.5 x the largest 99th percentile and count the slower solves in the last bin.
    top = max([1.5 * float(np.percentile(ms, 99)) for ms in all_ms if ms.size] or [1.0])
    bins = np.linspace(0.0, max(top, 1e-3), 60)
    for (controller, _), ms in zip(runs.items(), all_ms):
        color = _controller_color(controller, len(runs) == 1)
        ax_h.hist(np.minimum(ms, bins[-1]), bins=bins, alpha=0.5, color=color, label=controller)
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("solve time [ms]")
    ax_t.grid(True, alpha=0.3)
    ax_t.legend(fontsize=8, markerscale=4)
    ax_h.set_xlabel(f"solve time [ms] (slower than {bins[-1]:.2f} ms: last bin)")
    ax_h.set_ylabel("solves")
    ax_h.grid(True, alpha=0.3)
    ax_h.legend(fontsize=8)
    fig.suptitle(title or "MPC QP solve times")
    return _save(fig, path)


def plot_contact_forces(runs: Mapping[str, Logs], path: Path, *, title: str = "") -> Path:
    """Vertical contact forces f_z of the four feet (the MPC's f_0), one row per leg."""
    fig, axes = _new_figure(4, height=1.7)
    for ax, leg in zip(axes[:, 0], LEG_NAMES):
        for controller, logs in runs.items():
            t, f_z = select_columns(logs, "contact_forces", [f"f_{leg}_z"])
            color = _controller_color(controller, len(runs) == 1)
            ax.plot(
                t,
                f_z[:, 0],
                color=color,
                linestyle=_STYLE.get(controller, "-"),
                linewidth=1.0,
                label=controller,
            )
        ax.set_ylabel(f"{leg} f_z [N]")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8, ncol=len(runs))
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title or "vertical contact forces (MPC plan, first step)")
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
) -> list[Path]:
    """Write every plot of the run(s) into ``folder``.

    The x-y plane (Fig. 7) is drawn only when the reference travels in both x and y (the
    circle, the straight trot with its turns gives no y motion and is skipped).

    Args:
        runs: controller -> logs; one controller, or both on the same axes.
        folder: existing output folder.
        scenario: scenario name, for the titles.
        fall_times: controller -> fall time [s] or None, marked by a vertical line.

    Returns:
        The written files.
    """
    folder = Path(folder)
    label = f"{scenario}: {' vs '.join(runs)}"
    paths = [
        plot_x_y_yaw(
            runs,
            folder / PLOT_FILES["x_y_yaw"],
            title=f"{label} - x, y, yaw (cf. Fig. 4)",
            fall_times=fall_times,
        ),
        plot_position(
            runs,
            folder / PLOT_FILES["position"],
            title=f"{label} - position (cf. Fig. 6)",
            fall_times=fall_times,
        ),
        plot_attitude(
            runs,
            folder / PLOT_FILES["attitude"],
            title=f"{label} - attitude (cf. Figs. 5, 6)",
            fall_times=fall_times,
        ),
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
    paths.append(
        plot_contact_forces(
            runs, folder / PLOT_FILES["contact_forces"], title=f"{label} - vertical contact forces"
        )
    )
    return paths
