"""What the figures share: controller colors and line styles, the figure and its file,
the push windows shaded and the falls marked on every plot against time, the per-foot force
logs.

Matplotlib is used through :class:`matplotlib.figure.Figure` and the Agg canvas only (no
``pyplot``), so importing these modules changes no global backend and leaks no figures.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.core.modes import MODES, REASONS
from drake_qmpc.run.logs import Logs

__all__ = [
    "COLOR",
    "CONTACT_THRESHOLD_N",
    "STYLE",
    "PushWindows",
    "controller_color",
    "decorate",
    "figure_legend",
    "line_kwargs",
    "mark_fall",
    "mark_modes",
    "mode_changes_of",
    "new_figure",
    "per_foot_forces",
    "push_windows_of",
    "pushes_to_draw",
    "save_figure",
    "shade_pushes",
]

#: Line style of each controller (Fig. 5: convex dashed, proposed solid).
STYLE = {"proposed": "-", "convex": "--", "mit": "-."}
#: Color of each controller when several share the axes.
COLOR = {"proposed": "tab:blue", "convex": "tab:orange", "mit": "tab:green"}
#: A foot is in contact when the ground pushes it with more than this [N] (f_z measured).
CONTACT_THRESHOLD_N = 1.0
#: Push windows: (start, end) [s].
PushWindows = Sequence[tuple[float, float]]


def controller_color(controller: str, single: bool) -> str:
    """Fig. 4's blue for a lone run; with several controllers, one color each."""
    return "tab:blue" if single else COLOR.get(controller, "tab:purple")


def line_kwargs(controller: str, n_runs: int, color: str) -> dict:
    """Solid for a lone run; Fig. 5's solid (proposed) and dashed (convex) for both."""
    style = "-" if n_runs == 1 else STYLE.get(controller, "-.")
    return {"color": color, "linestyle": style, "label": controller}


def new_figure(rows: int, cols: int = 1, *, height: float = 2.2, width: float = 9.0):
    """A constrained-layout figure on the Agg canvas, ``height`` [in] a row and ``width``
    [in] wide, and its (rows, cols) axes."""
    fig = Figure(figsize=(width, height * rows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False)
    return fig, axes


def save_figure(fig: Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` (a PNG at 110 dpi) and return ``path``."""
    fig.savefig(path, dpi=110)
    return path


def mark_fall(ax, runs: Mapping[str, Logs], fall_times: Mapping[str, float | None]) -> None:
    """A black vertical line at each fall, named in the legend ("convex fell at 2.31 s")."""
    for controller, t_fall in fall_times.items():
        if t_fall is not None and controller in runs:
            ax.axvline(t_fall, color="black", linewidth=1.2, linestyle=STYLE.get(controller, "-"),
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


def shade_pushes(ax, windows: PushWindows) -> None:
    """Shade the push windows, named once in the legend."""
    for k, (t0, t1) in enumerate(windows):
        ax.axvspan(t0, t1, color="tab:purple", alpha=0.18, linewidth=0,
                   label="push" if k == 0 else None)


def mode_changes_of(logs: Logs) -> list[tuple[float, str, str]]:
    """Each change of the controller's mode after the start: (time [s], mode, reason), from
    the ``mode`` log (none without it)."""
    if "mode" not in logs:
        return []
    t = np.asarray(logs["mode"]["t"], dtype=float)
    x = np.asarray(logs["mode"]["x"], dtype=float).reshape(t.size, -1)
    names = {v: k for k, v in MODES.items()}
    at = np.flatnonzero(np.diff(x[:, 0]) != 0) + 1
    return [(float(t[i]), names.get(int(x[i, 0]), "?"), REASONS.get(int(x[i, 1]), "?"))
            for i in at]


def mark_modes(ax, runs: Mapping[str, Logs]) -> None:
    """A dotted grey line at each change of the controller's mode, its new mode written at
    the top ("lie_down (request)"); the reasons are also in ``metrics.json``."""
    for controller, logs in runs.items():
        for t, mode, reason in mode_changes_of(logs):
            ax.axvline(t, color="0.45", linewidth=0.9, linestyle=":")
            text = f"{mode} ({reason})" if len(runs) == 1 else f"{controller}: {mode}"
            ax.text(t, 0.98, " " + text, transform=ax.get_xaxis_transform(), fontsize=7,
                    color="0.3", va="top", ha="left", rotation=90)


def decorate(ax, runs, fall_times, pushes) -> None:
    """Shade the push windows, mark the falls and the mode changes (:func:`shade_pushes`,
    :func:`mark_fall`, :func:`mark_modes`)."""
    shade_pushes(ax, pushes or ())
    mark_fall(ax, runs, fall_times or {})
    mark_modes(ax, runs)


def pushes_to_draw(runs: Mapping[str, Logs], pushes: PushWindows | None) -> PushWindows:
    """The given windows, else the logged ones; only those starting before the logs end."""
    if pushes is None:
        pushes = next((w for w in map(push_windows_of, runs.values()) if w), [])
    t_end = max((float(np.asarray(lg["plant_state"]["t"])[-1]) for lg in runs.values()
                 if "plant_state" in lg and np.asarray(lg["plant_state"]["t"]).size),
                default=np.inf)
    return [(float(a), float(b)) for a, b in pushes if a < t_end]


def figure_legend(fig, axes) -> None:
    """One legend below the figure for the labels of all ``axes`` (each label once)."""
    handles: dict = {}
    for ax in axes:
        for h, n in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(n, h)
    if handles:
        fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                   fontsize=8, ncol=min(len(handles), 8))


def per_foot_forces(logs: Logs, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    """t (N,), forces (N, 4, 3) of a per-foot force log, or None if it was not logged."""
    if name not in logs:
        return None
    t = np.asarray(logs[name]["t"], dtype=float)
    f = np.asarray(logs[name]["x"], dtype=float).reshape(t.size, -1)
    if f.shape[1] != 3 * len(LEG_NAMES):
        return None
    return t, f.reshape(t.size, len(LEG_NAMES), 3)
