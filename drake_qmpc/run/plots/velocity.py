"""Commanded (or reference) against actual velocity, in the heading frame."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from drake_qmpc.run.logs import Logs, body_pose, select_columns
from drake_qmpc.run.plots.common import (
    PushWindows,
    controller_color,
    decorate,
    line_kwargs,
    new_figure,
    pushes_to_draw,
    save_figure,
)

__all__ = ["plot_velocity"]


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
    pushes = pushes_to_draw(runs, pushes)
    command = _command_velocity(runs)
    ref_t, ref_v = _reference_velocity(runs)
    # With a command, the reference is the command after its limits and smoothing.
    kind = "commanded" if command is not None else "reference"
    fig, axes = new_figure(3, height=2.0)
    single = len(runs) == 1
    for controller, logs in runs.items():
        t, x = select_columns(logs, "plant_state", ["vx", "vy", "wz"])
        _, _, rpy = body_pose(logs, "plant_state")
        vel = _heading_velocity(t, x[:, 0:2], rpy[:, 2], x[:, 2])
        smooth = _smooth(t, vel, smoothing)
        color = controller_color(controller, single)
        for j, ax in enumerate(axes[:, 0]):
            ax.plot(t, vel[:, j], color=color, linewidth=0.5, alpha=0.35)
            ax.plot(t, smooth[:, j], linewidth=1.4,
                    **line_kwargs(controller, len(runs), color))
    for j, ax in enumerate(axes[:, 0]):
        name, unit = _VELOCITY_AXES[j]
        if command is not None:
            ax.step(command[0], command[1][:, j], where="post", color="black",
                    linestyle="--", linewidth=1.0, label="command (as asked)")
        ax.plot(ref_t, ref_v[:, j], color="tab:red", linestyle=":", linewidth=1.8,
                label="reference (command after its limits)" if command is not None
                else "reference")
        decorate(ax, runs, fall_times, pushes)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=len(runs) + 3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title or f"{kind} against actual velocity (heading frame; thick: "
                          f"{smoothing:g} s average)")
    return save_figure(fig, path)
