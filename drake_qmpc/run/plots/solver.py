"""The MPC's QP solve times: over time and as a histogram, fallbacks marked."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from drake_qmpc.core.metrics import new_solve_rows
from drake_qmpc.run.logs import Logs, select_columns
from drake_qmpc.run.plots.common import controller_color, new_figure, save_figure

__all__ = ["plot_solve_times", "solve_time_axis_limit"]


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
    fig, axes = new_figure(1, 2, height=3.2, width=11.0)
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
        color = controller_color(controller, single)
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
        color = controller_color(controller, single)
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
    return save_figure(fig, path)
